#!/usr/bin/env python3
"""bench_accuracy.py BUILD OUT_JSON [--quick]: the accuracy side of issue 6's real-time factors.

For each variant of the paper car, the 90 km/h lane change (config/scenarios/lane_change_90.yaml)
run for T s (10 s; --quick 3 s) twice with rtbush-batch (CSV values --exact): as the server
steps it (the model's table, stages and substeps at 1 ms) and with --reference (adaptive Dormand-Prince at the model's
rtol/atol, the same right-hand side). Reported per variant: the largest lateral (y) and planar
distance between the two chassis trajectories over the run, the distance at the end, the
lateral displacement peak of each, the table, stages and right-hand sides per tick. The figure
issue 6 compares with MuJoCo's (16 to 66 mm laterally in 10 s from its own fine-step reference).

Then the work-precision comparison (issue 18): the same lane change with each method of METHODS
(rkc2 and classical tables, each at several substeps per 1 ms tick; the stages of rkc2 and the
first substep count of each classical table chosen by the stable-step check, `auto`) against the
same reference run: error (the largest lateral and planar deviation) against cost per simulated
second (rtbush-batch's own wall time of its tick loop over the simulated time, the CSV written
every 10th tick so that formatting stays out of it), and right-hand sides per tick (the cost
that does not depend on the machine's load). MuJoCo's side of the comparison needs
libmujoco-dev; when it is not installed it is skipped, with the reason in the output.
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile


# (table, [substeps, ...]): "auto" is the stable-step check's choice, "xN" N times that choice
# mrkc2: the multirate rkc2 (server/engine/mrkc.c; on `ideal`, which has no bushing, it is rkc2)
METHODS_FULL = [("rkc2", ["1", "2", "4"]), ("mrkc2", ["1", "2"]), ("ralston", ["auto", "x2"]),
                ("rk4", ["auto", "x2"]), ("dormand_prince", ["auto"])]
METHODS_QUICK = [("rkc2", ["1", "2"]), ("mrkc2", ["1"]), ("rk4", ["auto"])]
EVERY = 10  # CSV rows of the work-precision runs (10 ms apart)


def batch(build, variant, duration, reference, csv_path, json_path, extra=()):
    exe = os.path.join(build, "rtbush-batch")
    cmd = [exe, "config/scenarios/lane_change_90.yaml", "--variant", variant, "--duration",
           str(duration), "--csv", csv_path, "--summary-json", json_path, "--exact"] + list(extra)
    if reference:
        cmd.append("--reference")
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    with open(json_path) as f:
        return json.load(f)


def trajectory(path):
    with open(path) as f:
        rows = csv.reader(f)
        head = next(rows)
        it, ix, iy = head.index("t"), head.index("x"), head.index("y")
        return [(float(r[it]), float(r[ix]), float(r[iy])) for r in rows]


def deviation(a, b):
    """Largest lateral and planar distance of trajectory a from b at a's tick times, and the
    planar distance at a's last row (b has a row at every time of a)."""
    ref = {round(t * 1e6): (x, y) for t, x, y in b}
    lat = dist = end = 0.0
    for t, x, y in a:
        k = round(t * 1e6)
        if k not in ref:
            raise RuntimeError("t = %.6f s is not a tick of the reference run" % t)
        rx, ry = ref[k]
        lat, dist = max(lat, abs(y - ry)), max(dist, math.hypot(x - rx, y - ry))
        end = math.hypot(x - rx, y - ry)
    return lat, dist, end


def mujoco_status(build):
    """(runnable, reason): MuJoCo's part runs bench_mujoco, which CMake builds only when it finds
    Debian's libmujoco-dev (mujoco/mujoco.h, libmujoco)."""
    exe = os.path.join(build, "bench_mujoco")
    if os.access(exe, os.X_OK):
        return True, "bench_mujoco built (libmujoco-dev found by CMake)"
    try:
        r = subprocess.run(["dpkg-query", "-W", "-f=${Status}", "libmujoco-dev"],
                           capture_output=True, text=True)
        pkg = ("installed" if r.returncode == 0 and "install ok installed" in r.stdout else
               "not installed")
    except OSError:
        pkg = "unknown (no dpkg-query)"
    return False, ("%s is not built: CMake builds it only when it finds libmujoco-dev "
                   "(mujoco/mujoco.h, libmujoco); libmujoco-dev is %s" % (exe, pkg))


def peak_lateral(traj):
    y0 = traj[0][2]
    return max(abs(y - y0) for _, _, y in traj)


def mujoco_part(build, outdir, quick, rb_refs, extra=(), sub="mujoco"):
    """bench_mujoco's runs (MJCF in outdir/mujoco), each against MuJoCo's own reference (RK4 at
    0.05 ms) and MuJoCo's reference against rtbush's reference of the same variant."""
    mjdir = os.path.join(outdir, sub)
    os.makedirs(mjdir, exist_ok=True)
    cmd = [os.path.join(build, "bench_mujoco"), ".", mjdir] + (["--quick"] if quick else []) + list(extra)
    load0 = open("/proc/loadavg").read().split()[:3]
    r = subprocess.run(cmd, capture_output=True, text=True)
    load1 = open("/proc/loadavg").read().split()[:3]
    sys.stdout.write(r.stdout)
    if r.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    with open(os.path.join(mjdir, "mujoco.json")) as f:
        mj = json.load(f)
    res = {"run": True, "command": " ".join(cmd), "mjcf_dir": mjdir,
           "mujoco_version": mj["mujoco_version"], "loadavg_before": load0,
           "loadavg_after": load1, "cost": "thread CPU time of the mj_step loop per simulated s",
           "variants": {}}
    for v, x in mj["variants"].items():
        ref = next(p for p in x["runs"] if p["reference"])
        rt = trajectory(ref["csv"])
        out = {k: x[k] for k in ("mjcf", "bodies", "dof", "equalities", "constraint_rows",
                                 "mass_kg", "eq_solref", "eq_solimp")}
        out["reference"] = {"integrator": ref["integrator"], "timestep_s": ref["timestep_s"],
                            "cost_per_sim_s": ref["cost_per_sim_s"]}
        rb = rb_refs.get(v)
        if rb:
            lat, dist, end = deviation(rt, rb)
            out["vs_rtbush_reference"] = {
                "max_lateral_deviation_m": lat, "max_planar_deviation_m": dist,
                "end_deviation_m": end, "lateral_peak_m": peak_lateral(rt),
                "lateral_peak_rtbush_m": peak_lateral(rb), "final_y_m": rt[-1][2],
                "final_y_rtbush_m": next(y for t, _, y in rb if abs(t - rt[-1][0]) < 1e-9)}
            c = out["vs_rtbush_reference"]
            print("mujoco    %-9s reference (RK4 0.05 ms) against rtbush's reference: lateral max "
                  "%.1f mm, planar max %.1f mm; lateral peak %.4f m (rtbush %.4f m), final y "
                  "%.4f m (rtbush %.4f m)" % (v, 1e3 * lat, 1e3 * dist, c["lateral_peak_m"],
                                               c["lateral_peak_rtbush_m"], c["final_y_m"],
                                               c["final_y_rtbush_m"]))
        pts = []
        for p in x["runs"]:
            if p["reference"]:
                continue
            q = {"integrator": p["integrator"], "timestep_s": p["timestep_s"],
                 "cost_per_sim_s": p["cost_per_sim_s"], "real_time_factor": p["real_time_factor"],
                 "diverged": p["diverged"], "t_end": p["t_end"],
                 "solver_iterations": p["solver_iterations"]}
            if not p["diverged"]:
                a = trajectory(p["csv"])
                lat, dist, end = deviation(a, rt)
                q.update({"max_lateral_deviation_m": lat, "max_planar_deviation_m": dist,
                          "end_deviation_m": end})
                if rb:
                    q["max_lateral_deviation_rtbush_ref_m"] = deviation(a, rb)[0]
                print("mujoco    %-9s %-5s dt %5.3f ms %8.2f ms per simulated s (%5.1f x real)"
                      "  lateral max %9.4f mm, planar max %9.4f mm" %
                      (v, p["integrator"], 1e3 * p["timestep_s"], 1e3 * p["cost_per_sim_s"],
                       p["real_time_factor"], 1e3 * lat, 1e3 * dist))
            else:
                print("mujoco    %-9s %-5s dt %5.3f ms diverged at t = %.3f s" %
                      (v, p["integrator"], 1e3 * p["timestep_s"], p["t_end"]))
            pts.append(q)
        out["points"] = pts
        res["variants"][v] = out
    return res


def work_precision(build, tmp, variant, ref, duration, methods):
    """Each method of methods on variant against the reference trajectory ref."""
    pts = []
    for table, steps in methods:
        auto = None
        for st in steps:
            if st.startswith("x"):
                if auto is None:
                    raise RuntimeError("%s: %s before auto" % (table, st))
                n = str(auto * int(st[1:]))
            else:
                n = st
            c = os.path.join(tmp, "wp_%s_%s_%s.csv" % (variant, table, st))
            j = os.path.join(tmp, "wp_%s_%s_%s.json" % (variant, table, st))
            extra = ["--table", table, "--substeps", n, "--every", str(EVERY)]
            try:
                s = batch(build, variant, duration, 0, c, j, extra)
            except RuntimeError as e:  # a configuration the stable-step check refuses
                print("%-9s %-15s substeps %-4s refused: %s" % (variant, table, n, e))
                pts.append({"table": table, "substeps_asked": n, "refused": str(e)[-300:]})
                continue
            integ = s.get("integrator", {})
            if st == "auto":
                auto = integ.get("substeps")
            lat, dist, end = deviation(trajectory(c), ref)
            p = {"table": table, "stages": integ.get("stages"), "substeps": integ.get("substeps"),
                 "substeps_asked": n, "rhs_per_tick": s.get("rhs_per_tick"),
                 "cost_per_sim_s": s["wall_time"] / s["duration"],
                 "real_time_factor": s.get("real_time_factor"),
                 "max_lateral_deviation_m": lat, "max_planar_deviation_m": dist,
                 "end_deviation_m": end}
            pts.append(p)
            print("%-9s %-15s %2s x %-3s %6.1f rhs/tick  %8.2f ms per simulated s (%5.1f x real)"
                  "  lateral max %9.4f mm, planar max %9.4f mm"
                  % (variant, table, p["stages"] or "-", p["substeps"], p["rhs_per_tick"],
                     1e3 * p["cost_per_sim_s"], p["real_time_factor"], 1e3 * lat, 1e3 * dist))
    return pts


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    build, out = sys.argv[1], sys.argv[2]
    quick = "--quick" in sys.argv[3:]
    duration = 3.0 if quick else 10.0
    methods = METHODS_QUICK if quick else METHODS_FULL
    res = {"scenario": "lane_change_90", "duration_s": duration, "variants": {},
           "work_precision": {"csv_every": EVERY, "methods": methods, "variants": {}}}
    with tempfile.TemporaryDirectory(prefix="rtbush_accuracy.") as tmp:
        for v in ("ideal", "bushing", "compliant"):
            p = {}
            for ref in (0, 1):
                c, j = os.path.join(tmp, "%s%d.csv" % (v, ref)), os.path.join(tmp, "%s%d.json" % (v, ref))
                p[ref] = (batch(build, v, duration, ref, c, j), trajectory(c))
            (sa, a), (sb, b) = p[0], p[1]
            n = min(len(a), len(b))
            if n == 0 or abs(a[n - 1][0] - b[n - 1][0]) > 1e-9:
                raise RuntimeError("%s: the two runs do not share their tick times" % v)
            lat = max(abs(a[i][2] - b[i][2]) for i in range(n))
            dist = max(math.hypot(a[i][1] - b[i][1], a[i][2] - b[i][2]) for i in range(n))
            end = math.hypot(a[n - 1][1] - b[n - 1][1], a[n - 1][2] - b[n - 1][2])
            integ = sa.get("integrator", {})
            res["variants"][v] = {
                "table": integ.get("table"), "stages": integ.get("stages"),
                "substeps": integ.get("substeps"), "rhs_per_tick": sa.get("rhs_per_tick"),
                "max_lateral_deviation_m": lat, "max_planar_deviation_m": dist,
                "end_deviation_m": end,
                "lateral_peak_m": sa["peaks"]["lateral_displacement"],
                "lateral_peak_reference_m": sb["peaks"]["lateral_displacement"],
                "ticks": n}
            print("%-9s %s %d x %d: over %.0f s, lateral deviation max %.2f mm, planar max %.2f mm, "
                  "at the end %.2f mm; lateral peak %.4f m (reference %.4f m)"
                  % (v, integ.get("table"), integ.get("stages") or 0, integ.get("substeps") or 0,
                     duration, 1e3 * lat, 1e3 * dist, 1e3 * end,
                     sa["peaks"]["lateral_displacement"], sb["peaks"]["lateral_displacement"]))
        print("work-precision: each method against the same reference (cost: rtbush-batch's wall"
              " time of its tick loop per simulated second)")
        for v in ("ideal", "bushing", "compliant"):
            ref = trajectory(os.path.join(tmp, "%s1.csv" % v))
            res["work_precision"]["variants"][v] = work_precision(build, tmp, v, ref, duration,
                                                                  methods)
        ok, why = mujoco_status(build)
        if ok:
            print("work-precision, MuJoCo (bench_mujoco: Euler and RK4 against RK4 at 0.05 "
                  "ms; cost: thread CPU time)")
            refs = {v: trajectory(os.path.join(tmp, "%s1.csv" % v)) for v in res["variants"]}
            res["work_precision"]["mujoco"] = mujoco_part(build, os.path.dirname(
                os.path.abspath(out)), quick, refs)
        else:
            res["work_precision"]["mujoco"] = {"run": False, "reason": why}
            print("work-precision, MuJoCo: skipped: %s" % why)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
