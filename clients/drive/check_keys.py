#!/usr/bin/env python3
"""check_keys.py DRIVER_INPUT.csv VEHICLE_STATE.csv RATE TAU PRESS_S: rtbush-drive's keyboard
run (--keys left@T0-T1, PRESS_S = T1 - T0, no joystick), as rtbush-log2csv wrote it from an LCM
log. The published hand-wheel angle (DRIVER_INPUT, by seq) must be:
  - exactly 0 before the press (at least 100 inputs);
  - positive (left, ISO 8855) while the key is held, rising at RATE rad/s (least-squares slope
    within 5 %: the drive integrates its own wall-clock steps, so only sampling jitter is left)
    for PRESS_S (peak RATE * PRESS_S within 5 %);
  - after the release, back to centre smoothly: monotone non-increasing, an exponential with
    time constant TAU (ln(angle) against time, least squares, within 10 %), no step between two
    inputs beyond the fastest documented rate times their time apart (at 500 Hz the largest is
    peak / TAU * 2 ms = 0.008 rad), and 0 at the end;
and the server's answer (VEHICLE_STATE) turns left: yaw rate peaks above +0.05 rad/s and never
goes below -0.5 times that peak. Prints the measured figures; exit 1 on a failure."""
import csv
import math
import sys


def fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def main():
    rate, tau, press = float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
    with open(sys.argv[1]) as f:
        di = sorted(csv.DictReader(f), key=lambda r: int(r["seq"]))
    t = [int(r["utime"]) * 1e-6 for r in di]
    a = [float(r["steering_wheel_angle"]) for r in di]
    fails = []
    i0 = next((i for i, v in enumerate(a) if v != 0), None)
    if i0 is None:
        print("FAIL: the steering never left 0")
        return 1
    ip = max(range(len(a)), key=lambda i: a[i])
    peak = a[ip]
    print("inputs %d; %d at 0 before the press; peak %.4f rad after %.3f s" %
          (len(a), i0, peak, t[ip] - t[i0]))
    if i0 < 100:
        fails.append("only %d inputs before the press" % i0)
    if any(v < 0 for v in a):
        fails.append("a left arrow gave a negative (right) angle")
    rise = [(t[i], a[i]) for i in range(i0, ip + 1)]
    slope = fit([x for x, _ in rise], [y for _, y in rise])
    print("rise: %.4f rad/s (controls: %.4f)" % (slope, rate))
    if abs(slope - rate) > 0.05 * rate:
        fails.append("rise rate %.4f, want %.4f" % (slope, rate))
    if abs(peak - rate * press) > 0.05 * rate * press:
        fails.append("peak %.4f, want %.4f" % (peak, rate * press))
    ret = a[ip:]
    if any(ret[i + 1] > ret[i] for i in range(len(ret) - 1)):
        fails.append("the return to centre is not monotone")
    # smooth: between two inputs the angle moves at most at the fastest documented rate (the
    # rise RATE, or the return's peak / TAU right after the release) over the time between them
    # plus one 2 ms publication period (utime is stamped when a message is sent, the angle was
    # integrated to the loop's own clock just before: the two can be a period apart), 10 % and
    # 1 mrad of slack. A stalled process (a loaded machine) sends its inputs further apart, and
    # their steps grow with the gap, not beyond it; a jump (0.1 rad or more) breaks this at once.
    vmax = max(rate, peak / tau)
    big = max(abs(a[i + 1] - a[i]) for i in range(len(a) - 1))
    worst = max(abs(a[i + 1] - a[i]) - (vmax * (1.1 * (t[i + 1] - t[i]) + 2e-3) + 1e-3)
                for i in range(len(a) - 1))
    print("largest step between two inputs %.4f rad; worst margin to %.2f rad/s x gap: %.4f rad" %
          (big, vmax, worst))
    if worst > 0:
        fails.append("a step %.4f rad above the rate limit times the gap" % worst)
    dec = [(t[i], math.log(a[i])) for i in range(ip, len(a)) if 0.02 < a[i] < 0.9 * peak]
    if len(dec) < 50:
        fails.append("only %d inputs on the return" % len(dec))
    else:
        got = -1.0 / fit([x for x, _ in dec], [y for _, y in dec])
        print("return to centre: time constant %.4f s (controls: %.4f)" % (got, tau))
        if abs(got - tau) > 0.1 * tau:
            fails.append("time constant %.4f, want %.4f" % (got, tau))
    if a[-1] != 0:
        fails.append("not centred at the end (%.3g rad)" % a[-1])
    with open(sys.argv[2]) as f:
        yr = [float(r["angular_velocity_2"]) for r in csv.DictReader(f)]
    top, low = max(yr), min(yr)
    print("VEHICLE_STATE: %d states, yaw rate max %.4f, min %.4f rad/s" % (len(yr), top, low))
    if not (top > 0.05 and low > -0.5 * top):
        fails.append("the car did not turn left (yaw rate %.4f .. %.4f)" % (low, top))
    for m in fails:
        print("FAIL: " + m)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
