#!/usr/bin/env python3
"""check_gears.py DRIVER_INPUT.csv VEHICLE_STATE.csv CLUTCH_HELD_S: rtbush-drive's powertrain
keys (test_drive_gears_netns.sh: e, e, c held, d, a) as rtbush-log2csv wrote them from an LCM
log. DRIVER_INPUT (by seq) must carry:
  - the gear sequence 1, 2, 3, 2, 100 (GEAR_DRIVE at the start, two gear-ups, a gear-down,
    GEAR_AUTO), each step once, in that order;
  - the clutch 0 or 1 only, 1 on one run of inputs lasting CLUTCH_HELD_S within 0.1 s, while the
    gear is 3;
Times are the logger's (log_utime), one clock for both channels. VEHICLE_STATE must show the engaged gear following: it reaches 2 after the first
gear-up, 3 after the second, 2 after the gear-down, each within 1 s of the request (the shift's
0.25 s neutral, gear 0, in between), and the clutch's engagement 0 while the pedal was down in
3rd. Prints the measured figures; exit 1 on a failure."""
import csv
import sys


def main():
    held = float(sys.argv[3])
    with open(sys.argv[1]) as f:
        di = sorted(csv.DictReader(f), key=lambda r: int(r["seq"]))
    with open(sys.argv[2]) as f:
        vs = sorted(csv.DictReader(f), key=lambda r: int(r["log_utime"]))
    fails = []
    t = [int(r["log_utime"]) * 1e-6 for r in di]
    gear = [int(r["gear"]) for r in di]
    clutch = [float(r["clutch"]) for r in di]
    steps, when = [gear[0]], [t[0]]
    for i in range(1, len(gear)):
        if gear[i] != gear[i - 1]:
            steps.append(gear[i]), when.append(t[i])
    print("DRIVER_INPUT: %d inputs, gear sequence %s at %s s" %
          (len(di), steps, ["%.3f" % (w - t[0]) for w in when]))
    if steps != [1, 2, 3, 2, 100]:
        fails.append("gear sequence %s, want [1, 2, 3, 2, 100]" % steps)
    if any(c not in (0.0, 1.0) for c in clutch):
        fails.append("clutch values other than 0 and 1")
    runs, i = [], 0
    while i < len(clutch):
        if clutch[i] == 1.0:
            j = i
            while j + 1 < len(clutch) and clutch[j + 1] == 1.0:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    if len(runs) != 1:
        fails.append("clutch pressed in %d runs, want 1" % len(runs))
    else:
        a, b = runs[0]
        dur = t[b] - t[a]
        print("clutch 1 for %.3f s (key held %.3f s), gear %s then" % (dur, held, gear[a:b + 1][0]))
        if abs(dur - held) > 0.1:
            fails.append("clutch held %.3f s on the bus, %.3f s by the key" % (dur, held))
        if set(gear[a:b + 1]) != {3}:
            fails.append("clutch pressed outside 3rd: %s" % sorted(set(gear[a:b + 1])))
    vt = [int(r["log_utime"]) * 1e-6 for r in vs]
    vg = [int(r["gear"]) for r in vs]
    ve = [float(r["clutch"]) for r in vs]
    if len(steps) >= 4:
        for k, want in ((1, 2), (2, 3), (3, 2)):
            t_req = when[k]
            reach = next((vt[i] for i in range(len(vt)) if vt[i] >= t_req and vg[i] == want), None)
            neutral = any(vg[i] == 0 for i in range(len(vt)) if t_req <= vt[i] <= (reach or 0))
            if reach is None:
                fails.append("VEHICLE_STATE never engaged gear %d after the request" % want)
                continue
            print("gear %d requested at %.3f s, engaged after %.3f s (neutral in between: %s)" %
                  (want, t_req - t[0], reach - t_req, neutral))
            if reach - t_req > 1.0:
                fails.append("gear %d engaged %.3f s after the request" % (want, reach - t_req))
            if not neutral:
                fails.append("no shift neutral before gear %d" % want)
    if runs:
        a, b = runs[0]
        t0, t1 = t[a] + 0.1, t[b]  # the server's input arrives within a tick or two
        eng = [ve[i] for i in range(len(vt)) if t0 <= vt[i] <= t1]
        print("clutch engagement while the pedal was down: %d states, max %.3f" %
              (len(eng), max(eng) if eng else -1))
        if not eng or max(eng) != 0.0:
            fails.append("the clutch was not open on VEHICLE_STATE while the pedal was down")
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
