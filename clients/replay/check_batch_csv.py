#!/usr/bin/env python3
"""check_batch_csv.py BATCH.csv VEHICLE_STATE.csv: rtbush-batch --exact's trajectory columns
against the VEHICLE_STATE rows rtbush-log2csv wrote from a lockstep replay of the same scenario,
as text: both sides print doubles with %.17g, so equal strings are equal doubles (bitwise).
Batch row k (after its t = 0 row) is the state after tick k, VEHICLE_STATE row `tick` = k.
Prints the number of ticks and columns compared; exit 1 on the first difference or when no
tick was compared."""
import csv
import sys

# batch column -> VEHICLE_STATE column (clients/replay/README.md)
PAIRS = [("x", "position_0"), ("y", "position_1"), ("z", "position_2"), ("roll", "rpy_0"),
         ("pitch", "rpy_1"), ("yaw", "rpy_2"), ("speed", "speed"), ("vx", "velocity_0"),
         ("vy", "velocity_1"), ("ay_body", "acceleration_1"), ("roll_rate", "angular_velocity_0"),
         ("yaw_rate", "angular_velocity_2"), ("steer_fl", "road_wheel_angle_0"),
         ("steer_fr", "road_wheel_angle_1")]
for i, w in enumerate(("fl", "fr", "rl", "rr")):
    PAIRS += [("fz_" + w, "wheel_load_%d" % i), ("fx_" + w, "tire_force_%d_0" % i),
              ("fy_" + w, "tire_force_%d_1" % i), ("spin_" + w, "wheel_spin_%d" % i)]


def main():
    with open(sys.argv[1]) as f:
        batch = list(csv.DictReader(f))
    with open(sys.argv[2]) as f:
        vs = list(csv.DictReader(f))
    n = 0
    for row in vs:
        k = int(row["tick"])
        if k < 1 or k >= len(batch):
            continue
        for b, v in PAIRS:
            if batch[k][b] != row[v]:
                print("tick %d: batch %s = %s, VEHICLE_STATE %s = %s" % (k, b, batch[k][b], v, row[v]))
                return 1
        n += 1
    print("rtbush-batch --exact = lockstep replay: %d ticks x %d columns, every digit of %%.17g"
          % (n, len(PAIRS)))
    return 0 if n > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
