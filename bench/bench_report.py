#!/usr/bin/env python3
"""bench_report.py: merge the outputs of make bench (tools/bench.sh) into bench/results.json,
print the summary table, draw docs/figures/perf_*.png with gnuplot and, with --doc, refresh the
generated table of docs/performance.md (between its bench:table markers).

Inputs in --out: suite.json (bench_suite), wake.json (bench_wake), server.json (bench_server),
loadavg_start.txt / loadavg_end.txt. Standard library only (python3 is a project dependency).
"""
import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys

# issue 6 targets, per simulated second at 1 kHz on this 2-core machine
TARGETS = {
    "bushing_x_real_time": 25.0,
    "compliant_x_real_time": 25.0,
    "ideal_x_real_time": 12.0,
    "wake_p99_us_1khz": 200.0,
    "input_to_state_p99_ms": 2.0,
    "bushing_tick_p50_us_issue4": 100.0,
}
# quoted in issue 6 (not measured here)
QUOTED = {
    "mujoco_2_2_compliant_arm_bushings_x_real_time": 22.0,
    "mujoco_2_2_ideal_rk4_x_real_time": 10.0,
    "mujoco_lateral_drift_mm_10s": [16, 66],
    "chrono_vehicle_10_sedan_x_real_time": 2.2,
    "chrono_vehicle_10_hmmwv_bushings_x_real_time": [0.3, 2.8],
}


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        print(f"bench_report: {path}: {e}", file=sys.stderr)
        return None


def run(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def machine(out):
    cpu, ident = "", {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                k, _, v = line.partition(":")
                k = k.strip()
                if k == "model name" and not cpu:
                    cpu = v.strip()
                elif k in ("cpu family", "model", "stepping", "cache size") and k not in ident:
                    ident[k] = v.strip()
    except OSError:
        pass
    lscpu = run(["lscpu"])
    mhz = re.search(r"^CPU max MHz:\s*(\S+)", lscpu, re.M)
    virt = re.search(r"^Hypervisor vendor:\s*(.+)$", lscpu, re.M)

    def la(name):
        try:
            with open(os.path.join(out, name)) as f:
                return [float(x) for x in f.read().split()[:3]]
        except (OSError, ValueError):
            return None

    return {
        "cpu_model": cpu or platform.processor(),
        "cpus_online": os.cpu_count(),
        "cpu_id": ident,
        "cpu_max_mhz": float(mhz.group(1)) if mhz else None,
        "hypervisor": virt.group(1).strip() if virt else None,
        "kernel": platform.release(),
        "loadavg_start": la("loadavg_start.txt"),
        "loadavg_end": la("loadavg_end.txt"),
        "note": "load average above ~0.3 means other work shared the 2 CPUs: p99 and max "
        "figures then measure the neighbours as much as rtbush (compare the cpu-time columns)",
    }


def build_info(out):
    cache = os.path.join(os.path.dirname(os.path.abspath(out)), "CMakeCache.txt")
    info = {}
    try:
        with open(cache) as f:
            for line in f:
                m = re.match(r"(CMAKE_BUILD_TYPE|CMAKE_C_COMPILER|RB_WERROR):\w+=(.*)", line)
                if m:
                    info[m.group(1)] = m.group(2)
    except OSError:
        pass
    cc = info.get("CMAKE_C_COMPILER")
    if cc:
        info["compiler_version"] = run([cc, "--version"]).splitlines()[0:1]
    try:
        with open("/usr/include/sundials/sundials_config.h") as f:
            m = re.search(r'SUNDIALS_VERSION\s+"([^"]+)"', f.read())
            info["sundials"] = m.group(1) if m else None
    except OSError:
        pass
    return info


def git_info():
    dirty = [l for l in run(["git", "status", "--porcelain", "--untracked-files=no"]).splitlines()]
    return {
        "commit": run(["git", "rev-parse", "HEAD"]),
        "describe": run(["git", "log", "-1", "--format=%h %s"]),
        "modified_tracked_files": len(dirty),
        "note": "the binaries were built from the working tree: modified files count as changes "
        "on top of the commit",
    }


def g(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def fmt(x, nd=1):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return f"{x:.{nd}f}"
    return str(x)


def targets(res):
    t = {}
    tick = res.get("tick_1khz") or {}
    for v, key in (("bushing", "bushing_x_real_time"), ("compliant", "compliant_x_real_time"),
                   ("ideal", "ideal_x_real_time")):
        x = g(tick, v, "real_time_factor_p50")
        t[key] = {"target": TARGETS[key], "measured_p50": x,
                  "measured_mean": g(tick, v, "real_time_factor_mean"),
                  "met_p50": x is not None and x >= TARGETS[key]}
    t["ideal_x_real_time"]["table_order_note"] = "rkc2: order 2"
    wake = g(res, "wake_latency", "cases") or []
    best = None
    for sched in ("SCHED_FIFO 80", "SCHED_OTHER"):
        for c in wake:
            if c["rate_hz"] == 1000 and c["neighbour"] == "none" and c["scheduling"] == sched:
                best = c
                break
        if best:
            break
    t["wake_p99_us_1khz"] = {"target": TARGETS["wake_p99_us_1khz"],
                             "measured": best["p99_us"] if best else None,
                             "scheduling": best["scheduling"] if best else None,
                             "met": bool(best) and best["p99_us"] < TARGETS["wake_p99_us_1khz"],
                             "note": "the target is for an idle machine"}
    its = g(res, "server", "input_to_state") or {}
    p99 = its.get("p99_ns")
    t["input_to_state_p99_ms"] = {"target": TARGETS["input_to_state_p99_ms"],
                                  "measured": p99 / 1e6 if p99 else None,
                                  "met": bool(p99) and p99 / 1e6 < TARGETS["input_to_state_p99_ms"]}
    b50 = g(tick, "bushing", "tick", "p50_us")
    t["bushing_tick_p50_us_issue4"] = {"target": TARGETS["bushing_tick_p50_us_issue4"],
                                       "aim": 50.0, "measured": b50,
                                       "met": b50 is not None and b50 <= 100.0}
    return t


def table(res):
    """The markdown table of the headline figures."""
    L = []
    m = res["machine"]
    L.append(f"Run: {res['date_utc']}, {res['mode']} mode, commit `{res['git']['commit'][:10]}` "
             f"({res['git']['modified_tracked_files']} modified tracked files), "
             f"{m['cpu_model']}, {m['cpus_online']} CPUs, load average "
             f"{m['loadavg_start']} before, {m['loadavg_end']} after, {res['wall_s']} s.")
    L.append("")
    L.append("| variant | rhs p50 (us) | rhs p99 | kinem. | forces+tires | bushings | "
             "constr. solve | rest |")
    L.append("|---|---|---|---|---|---|---|---|")
    for v in ("ideal", "bushing", "compliant"):
        r = g(res, "rhs", v)
        if not r:
            continue
        L.append(f"| {v} | {fmt(r['whole']['p50_us'], 2)} | {fmt(r['whole']['p99_us'], 2)} | "
                 f"{fmt(r['kinematics']['p50_us'], 2)} | {fmt(r['applied_forces']['p50_us'], 2)} | "
                 f"{fmt(r['bushings']['p50_us'], 2)} | {fmt(r['constraint_solve']['p50_us'], 2)} | "
                 f"{fmt(r['rest_p50_us'], 2)} |")
    L.append("")
    L.append("| variant | table, stages x substeps | rhs/tick | tick p50 (us) | p99 | max | "
             "cpu p99 | x real (p50) | plain loop p50 | rb_step / plain | SUNDIALS beyond rhs "
             "(us) | server tick p50 / p99 (us) | max rate (Hz), wall / cpu | stages tuned per rate, "
             "wall / cpu |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for v in ("ideal", "bushing", "compliant"):
        t = g(res, "tick_1khz", v)
        if not t:
            continue
        st = g(res, "server", "tick_cost_1khz", v) or {}
        sr = g(res, "sustainable_rate", v) or {}

        def rate(key, bound):
            x, b = sr.get(key), sr.get(bound)
            if x is None:
                return "-"
            return {"at_least": ">= ", "below": "< "}.get(b, "") + f"{x:.0f}"

        sp = (f"{st['compute_p50_ns'] / 1e3:.1f} / {st['compute_p99_ns'] / 1e3:.1f}"
              if st.get("compute_p50_ns") else "-")
        # no plain loop for mrkc2 (the multirate coupling has no Butcher table)
        plain = (f"{fmt(t['plain_tick']['p50_us'])} ({fmt(t['plain_rhs_per_tick'], 0)} rhs)"
                 if "plain_tick" in t else "-")
        L.append(f"| {v} | {t['table']} {t['stages']} x {t['substeps']} | "
                 f"{fmt(t['rhs_per_tick'], 1)} | {fmt(t['tick']['p50_us'])} | "
                 f"{fmt(t['tick']['p99_us'])} | {fmt(t['tick']['max_us'])} | "
                 f"{fmt(t['tick_cpu']['p99_us'])} | {fmt(t['real_time_factor_p50'])} | "
                 f"{plain} | "
                 f"{fmt(t.get('tick_over_plain_p50'), 2)} | "
                 f"{fmt(t.get('sundials_overhead_p50_us'))} | "
                 f"{sp} | {rate('max_rate_hz', 'max_rate_bound')} / "
                 f"{rate('max_rate_cpu_hz', 'max_rate_cpu_bound')} | "
                 f"{rate('tuned_max_rate_hz', 'tuned_max_rate_bound')} / "
                 f"{rate('tuned_max_rate_cpu_hz', 'tuned_max_rate_cpu_bound')} |")
    L.append("")
    wake = g(res, "wake_latency", "cases") or []
    if wake:
        L.append("| wake latency (us) | neighbour | 1 kHz p50 / p99 / p99.9 / max | 2 kHz | 4 kHz |")
        L.append("|---|---|---|---|---|")
        for sched in ("SCHED_OTHER", "SCHED_FIFO 80"):
            for nb in ("none", "busy_same_cpu", "busy_other_cpu"):
                row = [c for c in wake if c["scheduling"] == sched and c["neighbour"] == nb]
                if not row:
                    continue
                cells = []
                for hz in (1000, 2000, 4000):
                    c = [x for x in row if x["rate_hz"] == hz]
                    cells.append(" / ".join(fmt(c[0][k]) for k in ("p50_us", "p99_us", "p999_us",
                                                                   "max_us")) if c else "-")
                L.append(f"| {sched} | {nb} | " + " | ".join(cells) + " |")
        if not g(res, "wake_latency", "sched_fifo_permitted"):
            L.append("")
            L.append(f"SCHED_FIFO was not permitted: {g(res, 'wake_latency', 'sched_fifo_message')}")
        L.append("")
    its = g(res, "server", "input_to_state") or {}
    if its.get("ran"):
        L.append(f"Input-to-state over LCM udpm (ttl=0, private namespace, realtime 1 kHz server): "
                 f"{its['samples']} samples, {its['lost']} lost, p50 {its['p50_ns'] / 1e3:.0f} us, "
                 f"p99 {its['p99_ns'] / 1e3:.0f} us, p99.9 {its['p999_ns'] / 1e3:.0f} us, "
                 f"max {its['max_ns'] / 1e3:.0f} us.")
    else:
        L.append(f"Input-to-state: not measured ({its.get('why', 'no figures')}).")
    L.append("")
    sc = res.get("scaling") or {}
    if sc:
        L.append("| scaling series | bodies | cost per simulated s (s) | x real | fit slope "
                 "(ms per body per sim s) | R^2 | per-body cost, largest / smallest |")
        L.append("|---|---|---|---|---|---|---|")
        for key, s in sc.items():
            if not isinstance(s, dict) or "points" not in s:
                continue
            pts = s["points"]
            bodies = ", ".join(str(p["bodies"]) for p in pts)
            cost = ", ".join("%.3g" % p["cost_per_sim_s"] for p in pts)
            rtf = ", ".join("%.1f" % p["real_time_factor"] for p in pts)
            L.append(f"| {key} | {bodies} | {cost} | {rtf} | "
                     f"{1e3 * s['fit_slope_s_per_body']:.3f} | {s['fit_r2']:.4f} | "
                     f"{s['cost_per_body_ratio_last_first']:.2f} |")
        L.append("")
    acc = res.get("accuracy") or {}
    if acc.get("variants"):
        L.append(f"Accuracy at 1 ms against the reference integrator (adaptive Dormand-Prince, same "
                 f"right-hand side), {acc['scenario']}, {acc['duration_s']:.0f} s:")
        L.append("")
        L.append("| variant | table, stages x substeps | rhs/tick | lateral deviation max (mm) | "
                 "planar max (mm) | at the end (mm) | lateral peak (m), fixed / reference |")
        L.append("|---|---|---|---|---|---|---|")
        for v, x in acc["variants"].items():
            L.append(f"| {v} | {x['table']} {x['stages']} x {x['substeps']} | "
                     f"{fmt(x['rhs_per_tick'])} | {1e3 * x['max_lateral_deviation_m']:.2f} | "
                     f"{1e3 * x['max_planar_deviation_m']:.2f} | {1e3 * x['end_deviation_m']:.2f} | "
                     f"{x['lateral_peak_m']:.4f} / {x['lateral_peak_reference_m']:.4f} |")
        L.append("")
    wp = acc.get("work_precision") or {}
    if wp.get("variants"):
        L.append(f"Work-precision (issue 18), {acc['scenario']}, {acc['duration_s']:.0f} s, each "
                 f"method against the same reference run; cost = rtbush-batch's wall time of its "
                 f"tick loop per simulated second (ms; 1000 / cost = times real time):")
        L.append("")
        L.append("| variant | table | stages x substeps | rhs/tick | cost (ms per sim s) | x real | "
                 "lateral deviation max (mm) | planar max (mm) |")
        L.append("|---|---|---|---|---|---|---|---|")
        for v, pts in wp["variants"].items():
            for p in pts:
                if "refused" in p:
                    L.append(f"| {v} | {p['table']} | - x {p['substeps_asked']} | - | - | - | "
                             f"refused | - |")
                    continue
                L.append(f"| {v} | {p['table']} | {p['stages'] or '-'} x {p['substeps']} | "
                         f"{fmt(p['rhs_per_tick'])} | {1e3 * p['cost_per_sim_s']:.1f} | "
                         f"{fmt(p['real_time_factor'])} | "
                         f"{1e3 * p['max_lateral_deviation_m']:.4g} | "
                         f"{1e3 * p['max_planar_deviation_m']:.4g} |")
        L.append("")
        mj = wp.get("mujoco") or {}
        if not mj.get("run"):
            L.append(f"MuJoCo's work-precision: not run ({mj.get('reason', 'no reason given')}).")
            L.append("")
        else:
            L.append(f"MuJoCo {mj.get('mujoco_version')} on the MJCF of the car (bench_mujoco, "
                     f"docs/performance.md MJ1..), against its own reference (RK4 at 0.05 ms); "
                     f"cost = thread CPU time per simulated second, load "
                     f"{' '.join(mj.get('loadavg_before', []))}:")
            L.append("")
            L.append("| variant | integrator | step (ms) | cost (ms per sim s) | x real | "
                     "lateral deviation max (mm) | planar max (mm) | lateral from rtbush's "
                     "reference (mm) |")
            L.append("|---|---|---|---|---|---|---|---|")
            for v, x in mj["variants"].items():
                for p in x["points"]:
                    if p["diverged"]:
                        L.append(f"| {v} | {p['integrator']} | {1e3 * p['timestep_s']:g} | - | - | "
                                 f"diverged at {p['t_end']:.3f} s | - | - |")
                        continue
                    rbl = p.get("max_lateral_deviation_rtbush_ref_m")
                    L.append(f"| {v} | {p['integrator']} | {1e3 * p['timestep_s']:g} | "
                             f"{1e3 * p['cost_per_sim_s']:.1f} | {p['real_time_factor']:.1f} | "
                             f"{1e3 * p['max_lateral_deviation_m']:.4g} | "
                             f"{1e3 * p['max_planar_deviation_m']:.4g} | "
                             f"{'-' if rbl is None else format(1e3 * rbl, '.4g')} |")
            for v, x in mj["variants"].items():
                c = x.get("vs_rtbush_reference")
                if c:
                    L.append("")
                    L.append(f"MuJoCo's reference against rtbush's ({v}): lateral max "
                             f"{1e3 * c['max_lateral_deviation_m']:.1f} mm, planar max "
                             f"{1e3 * c['max_planar_deviation_m']:.1f} mm; lateral peak "
                             f"{c['lateral_peak_m']:.4f} m (rtbush {c['lateral_peak_rtbush_m']:.4f} m), "
                             f"final y {c['final_y_m']:.4f} m (rtbush {c['final_y_rtbush_m']:.4f} m).")
            L.append("")
    L.append("| issue 6 target | target | measured | met |")
    L.append("|---|---|---|---|")
    for k, t in res["targets"].items():
        meas = t.get("measured_p50", t.get("measured"))
        met = t.get("met_p50", t.get("met"))
        L.append(f"| {k} | {t['target']} | {fmt(meas, 2)} | {fmt(met)} |")
    return "\n".join(L)


def gp_escape(s):
    return s.replace('"', "'")


def plots(res, out, figdir):
    if not shutil.which("gnuplot"):
        print("bench_report: gnuplot not found, no plots", file=sys.stderr)
        return []
    os.makedirs(figdir, exist_ok=True)
    made = []
    sub = (f"{res['machine']['cpu_model']}, load {res['machine']['loadavg_start']}, "
           f"{res['date_utc'][:16]}, {res['mode']}, {res['git']['commit'][:8]}")
    head = ("set terminal pngcairo size 1100,620 font 'Sans,10'\n"
            "set termoption noenhanced\nset grid\nset key top left\n")

    def gp(name, script):
        path = os.path.join(out, name + ".gp")
        png = os.path.join(figdir, name + ".png")
        with open(path, "w") as f:
            f.write(head + f"set output '{png}'\n" + script)
        r = subprocess.run(["gnuplot", path], capture_output=True, text=True)
        if r.returncode:
            print(f"bench_report: gnuplot {name}: {r.stderr.strip()}", file=sys.stderr)
        else:
            made.append(png)

    # scaling
    sc = res.get("scaling") or {}
    series = [(k, s) for k, s in sc.items() if isinstance(s, dict) and "points" in s]
    if series:
        plots_l = []
        for k, s in series:
            dat = os.path.join(out, f"scaling_{k}.dat")
            with open(dat, "w") as f:
                f.write("# bodies cost_per_sim_s rhs_p50_us\n")
                for p in s["points"]:
                    f.write(f"{p['bodies']} {p['cost_per_sim_s']} {p['rhs_p50_us']}\n")
            plots_l.append((k, s, dat))
        sc_script = (f"set multiplot layout 1,2 title \"Cost per simulated second at 1 kHz "
                     f"(tick p50 x 1000) against bodies\\n{gp_escape(sub)}\"\n"
                     "set xlabel 'bodies'\nset ylabel 'wall s per simulated s'\n")
        for group, title in (("chain", "chains of links (ideal: zonneveld, bushings: rkc2)"),
                             ("cars", "N paper cars in one model")):
            parts = []
            for k, s, dat in plots_l:
                if not k.startswith(group):
                    continue
                a, b = s["fit_intercept_s"], s["fit_slope_s_per_body"]
                parts.append(f"'{dat}' u 1:2 w lp pt 7 t '{k} (R^2 {s['fit_r2']:.3f})'")
                parts.append(f"{a}+{b}*x w l dt 2 notitle")
            if parts:
                sc_script += f"set title '{title}'\nplot " + ", ".join(parts) + "\n"
        sc_script += "unset multiplot\n"
        gp("perf_scaling", sc_script)

    # work-precision: error against cost, per variant and method
    wp = g(res, "accuracy", "work_precision", "variants") or {}
    if wp:
        cols = {"rkc2": "#d95f02", "ralston": "#1b9e77", "rk4": "#7570b3",
                "dormand_prince": "#e7298a", "mri": "#66a61e"}
        wp_script = (f"set multiplot layout 1,{len(wp)} title \"Work-precision, lane change "
                     f"{g(res, 'accuracy', 'duration_s')} s at 1 ms ticks: deviation from the "
                     f"reference against cost (solid lateral, dashed planar)\\n{gp_escape(sub)}\"\n"
                     "set logscale xy\nset format y '%g'\nset xlabel 'ms wall per simulated s'\n"
                     "set ylabel 'max deviation (mm)'\nset key bottom left\n")
        for v, pts in wp.items():
            parts = []
            for tb in dict.fromkeys(p["table"] for p in pts):
                dat = os.path.join(out, f"wp_{v}_{tb}.dat")
                with open(dat, "w") as f:
                    f.write("# cost_ms lateral_mm planar_mm rhs_per_tick label\n")
                    for p in pts:
                        if p["table"] == tb and "refused" not in p:
                            f.write(f"{1e3 * p['cost_per_sim_s']} "
                                    f"{max(1e3 * p['max_lateral_deviation_m'], 1e-9)} "
                                    f"{max(1e3 * p['max_planar_deviation_m'], 1e-9)} "
                                    f"{p['rhs_per_tick']} {p['stages'] or ''}x{p['substeps']}\n")
                lc = f"lc rgb '{cols.get(tb, '#666666')}'"
                parts.append(f"'{dat}' u 1:2 w lp pt 7 {lc} t '{tb}'")
                parts.append(f"'{dat}' u 1:3 w lp dt 2 pt 6 {lc} notitle")
                parts.append(f"'{dat}' u 1:2:5 w labels offset 0.6,0.6 font ',8' notitle")
            mjv = (g(res, "accuracy", "work_precision", "mujoco", "variants") or {}).get(v)
            for integ, col in (("euler", "#000000"), ("rk4", "#a6761d")):
                mp = [p for p in (mjv or {}).get("points", [])
                      if p["integrator"] == integ and not p["diverged"]]
                if not mp:
                    continue
                dat = os.path.join(out, f"wp_{v}_mujoco_{integ}.dat")
                with open(dat, "w") as f:
                    f.write("# cost_ms lateral_mm planar_mm label (MuJoCo, its own reference)\n")
                    for p in mp:
                        f.write(f"{1e3 * p['cost_per_sim_s']} "
                                f"{max(1e3 * p['max_lateral_deviation_m'], 1e-9)} "
                                f"{max(1e3 * p['max_planar_deviation_m'], 1e-9)} "
                                f"{1e3 * p['timestep_s']:g}ms\n")
                lc = f"lc rgb '{col}'"
                parts.append(f"'{dat}' u 1:2 w lp pt 5 {lc} t 'MuJoCo {integ} (CPU time)'")
                parts.append(f"'{dat}' u 1:3 w lp dt 2 pt 4 {lc} notitle")
                parts.append(f"'{dat}' u 1:2:4 w labels offset 0.6,-0.6 font ',8' notitle")
            wp_script += f"set title '{v}'\nplot " + ", ".join(parts) + "\n"
        wp_script += "unset multiplot\n"
        gp("perf_work_precision", wp_script)

    # rhs stages
    rhs = res.get("rhs") or {}
    if rhs:
        dat = os.path.join(out, "rhs_stages.dat")
        with open(dat, "w") as f:
            f.write("# variant kinematics forces bushings solve rest\n")
            for v in ("ideal", "bushing", "compliant"):
                r = rhs.get(v)
                if r:
                    f.write(f"{v} {r['kinematics']['p50_us']} {r['applied_forces']['p50_us']} "
                            f"{r['bushings']['p50_us']} {r['constraint_solve']['p50_us']} "
                            f"{max(r['rest_p50_us'], 0)}\n")
        gp("perf_rhs_stages",
           f"set title \"Right-hand side by stage (p50, us)\\n{gp_escape(sub)}\"\n"
           "set style data histograms\nset style histogram rowstacked\n"
           "set style fill solid 0.8 border -1\nset boxwidth 0.6\nset ylabel 'us'\n"
           "set key outside right\n"
           f"plot '{dat}' u 2:xtic(1) t 'kinematics', '' u 3 t 'applied forces + tires', "
           "'' u 4 t 'bushings', '' u 5 t 'constraint solve', '' u 6 t 'rest'\n")

    # tick: rb_step vs plain
    tick = res.get("tick_1khz") or {}
    if tick:
        dat = os.path.join(out, "tick.dat")
        with open(dat, "w") as f:
            f.write("# variant step_p50 step_p99 plain_p50 plain_p99 cpu_p99\n")
            for v in ("ideal", "bushing", "compliant"):
                t = tick.get(v)
                if t:
                    pl = t.get("plain_tick") or {}  # none for mrkc2: NaN, a gap in the plot
                    f.write(f"{v} {t['tick']['p50_us']} {t['tick']['p99_us']} "
                            f"{pl.get('p50_us', 'NaN')} {pl.get('p99_us', 'NaN')} "
                            f"{t['tick_cpu']['p99_us']}\n")
        gp("perf_tick",
           f"set title \"1 kHz tick (us): rb_step (SUNDIALS ERKStep) and a plain loop of the same "
           f"table; budget 800 us\\n{gp_escape(sub)}\"\n"
           "set style data histograms\nset style histogram clustered gap 1\n"
           "set style fill solid 0.8 border -1\nset logscale y\nset ylabel 'us (log)'\n"
           "set key outside right\n"
           f"plot '{dat}' u 2:xtic(1) t 'rb_step p50', '' u 3 t 'rb_step p99', "
           "'' u 6 t 'rb_step cpu-time p99', '' u 4 t 'plain p50', '' u 5 t 'plain p99', "
           "800 w l lw 2 dt 2 t 'budget (80 % of 1 ms)'\n")

    # sustainable rate
    sr = res.get("sustainable_rate") or {}
    parts = []
    colours = {"ideal": "#1b9e77", "bushing": "#d95f02", "compliant": "#7570b3"}
    for v in ("ideal", "bushing", "compliant"):
        s = sr.get(v)
        if not s:
            continue
        dat = os.path.join(out, f"rate_{v}.dat")
        with open(dat, "w") as f:
            f.write("# rate p99/budget cpu_p99/budget tuned_cpu_p99/budget\n")
            for p in s["points"]:
                tuned = p.get("tuned_cpu_p99_over_budget", "NaN")
                f.write(f"{p['rate_hz']} {p['p99_over_budget']} {p['cpu_p99_over_budget']} "
                        f"{tuned}\n")
        lc = f"lc rgb '{colours[v]}'"
        parts.append(f"'{dat}' u 1:2 w lp pt 7 {lc} t '{v} wall p99'")
        parts.append(f"'{dat}' u 1:3 w lp dt 3 pt 6 {lc} t '{v} cpu-time p99'")
        if any("tuned_cpu_p99_over_budget" in p for p in s["points"]):
            parts.append(f"'{dat}' u 1:4 w lp dt 4 pt 4 {lc} t '{v} cpu-time p99, stages tuned'")
    if parts:
        gp("perf_rate",
           f"set title \"Tick p99 over its budget (80 % of the period) against the tick rate "
           f"(the server's substeps at each rate)\\n{gp_escape(sub)}\"\n"
           "set logscale xy\nset xlabel 'tick rate (Hz)'\nset ylabel 'p99 / budget'\n"
           "set key outside right\n"
           "plot " + ", ".join(parts) + ", 1 w l lw 2 dt 2 t 'sustainable limit'\n")

    # wake latency
    wake = g(res, "wake_latency", "cases") or []
    if wake:
        dat = os.path.join(out, "wake.dat")
        with open(dat, "w") as f:
            f.write("# case p50 p99 p999 max\n")
            for c in wake:
                label = (f"{c['rate_hz'] // 1000}k/{'FIFO' if 'FIFO' in c['scheduling'] else 'OTHER'}"
                         f"/{c['neighbour'].replace('busy_', '').replace('_cpu', '')}")
                f.write(f"{label} {c['p50_us']} {c['p99_us']} {c['p999_us']} {c['max_us']}\n")
        gp("perf_wake",
           f"set title \"Tick-loop wake latency (us): rate / scheduling / busy neighbour\\n"
           f"{gp_escape(sub)}\"\n"
           "set style data histograms\nset style histogram clustered gap 1\n"
           "set style fill solid 0.8 border -1\nset logscale y\nset ylabel 'us (log)'\n"
           "set xtics rotate by -45\nset key outside right\n"
           f"plot '{dat}' u 2:xtic(1) t 'p50', '' u 3 t 'p99', '' u 4 t 'p99.9', '' u 5 t 'max', "
           "200 w l lw 2 dt 2 t 'target p99 at 1 kHz'\n")
    return made


def update_doc(doc, text):
    try:
        with open(doc) as f:
            s = f.read()
    except OSError as e:
        print(f"bench_report: {doc}: {e}", file=sys.stderr)
        return False
    b, e = "<!-- bench:table:begin (generated by make bench; do not edit by hand) -->", \
        "<!-- bench:table:end -->"
    if b not in s or e not in s:
        print(f"bench_report: {doc} has no bench:table markers; not updated", file=sys.stderr)
        return False
    i, j = s.index(b) + len(b), s.index(e)
    with open(doc, "w") as f:
        f.write(s[:i] + "\n" + text + "\n" + s[j:])
    return True


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--results", required=True)
    ap.add_argument("--figures", required=True)
    ap.add_argument("--doc")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--wall", type=float, default=None)
    a = ap.parse_args()
    suite = load(os.path.join(a.out, "suite.json")) or {}
    wake = load(os.path.join(a.out, "wake.json"))
    server = load(os.path.join(a.out, "server.json"))
    res = {
        "schema": "rtbush-bench/1",
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "mode": "quick" if a.quick else "full",
        "git": git_info(),
        "machine": machine(a.out),
        "build": build_info(a.out),
        "wall_s": a.wall,
        "units": "us = microseconds; *_ns nanoseconds; cost_per_sim_s = wall s per simulated s",
    }
    for k in ("rhs", "tick_1khz", "sustainable_rate", "scaling"):
        if k in suite:
            res[k] = suite[k]
    res["suite_loadavg"] = {"start": suite.get("loadavg_start"), "end": suite.get("loadavg_end")}
    if wake:
        res["wake_latency"] = wake
    if server:
        res["server"] = {k: server[k] for k in ("machine", "tick_cost_1khz", "input_to_state")
                         if k in server}
    accuracy = load(os.path.join(a.out, "accuracy.json"))
    if accuracy:
        res["accuracy"] = accuracy
    res["targets"] = targets(res)
    res["quoted_in_issue_6"] = QUOTED
    with open(a.results, "w") as f:
        json.dump(res, f, indent=1)
        f.write("\n")
    text = table(res)
    print("== summary (bench/results.json)\n")
    print(text)
    made = plots(res, a.out, a.figures)
    res["figures"] = made
    with open(a.results, "w") as f:
        json.dump(res, f, indent=1)
        f.write("\n")
    print("\nwrote " + a.results + (", " + ", ".join(made) if made else ""))
    if a.doc and update_doc(a.doc, text):
        print("updated the generated table of " + a.doc)


if __name__ == "__main__":
    main()
