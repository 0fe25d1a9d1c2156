#!/usr/bin/env python3
"""bench_accuracy.py BUILD OUT_JSON [--quick]: the accuracy side of issue 6's real-time factors.

For each variant of the paper car, the 90 km/h lane change (config/scenarios/lane_change_90.yaml)
run for T s (10 s; --quick 3 s) twice with rtbush-batch: as the server steps it (the model's
table, stages and substeps at 1 ms) and with --reference (adaptive Dormand-Prince at the model's
rtol/atol, the same right-hand side). Reported per variant: the largest lateral (y) and planar
distance between the two chassis trajectories over the run, the distance at the end, the
lateral displacement peak of each, the table, stages and right-hand sides per tick. The figure
issue 6 compares with MuJoCo's (16 to 66 mm laterally in 10 s from its own fine-step reference).
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile


def batch(build, variant, duration, reference, csv_path, json_path):
    exe = os.path.join(build, "rtbush-batch")
    cmd = [exe, "config/scenarios/lane_change_90.yaml", "--variant", variant, "--duration",
           str(duration), "--csv", csv_path, "--summary-json", json_path]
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


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    build, out = sys.argv[1], sys.argv[2]
    duration = 3.0 if "--quick" in sys.argv[3:] else 10.0
    res = {"scenario": "lane_change_90", "duration_s": duration, "variants": {}}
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
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
