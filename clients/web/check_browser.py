"""check_browser.py RESULT_OUT VEHICLE_STATE.csv: the speeds the page showed (test_browser.mjs's
RESULT line: the HUD's km/h with one decimal and the sim time in s with three) against the
logged VEHICLE_STATE at that time: equal within the 0.05 km/h of the rounding shown."""
import csv, json, sys

res = None
for line in open(sys.argv[1]):
    if line.startswith("RESULT "):
        res = json.loads(line[7:])
assert res and res.get("samples"), "no samples in %s" % sys.argv[1]
rows = {}
with open(sys.argv[2]) as f:
    for r in csv.DictReader(f):
        rows[int(r["utime"])] = float(r["speed"])
print("webgl renderer: %s; %.1f frames/s at 1280x720" % (res.get("webgl"), res["fps"]))
print("pixels: %s" % res["pixels"])
print("road under the car: %s" % res.get("road"))
for k in ("key_left", "key_right", "pad_left", "pad_right"):
    print("%s: %s" % (k, res[k]))
n = 0
for s in res["samples"]:
    ut = round(float(s["t"]) * 1e6)
    assert ut in rows, "no VEHICLE_STATE at utime %d in the log" % ut
    kmh = rows[ut] * 3.6
    shown = float(s["speed"])
    print("t %s s: shown %s km/h, VEHICLE_STATE %.4f km/h" % (s["t"], s["speed"], kmh))
    assert abs(kmh - shown) <= 0.05 + 1e-9, "shown %s, logged %.4f km/h" % (s["speed"], kmh)
    n += 1
assert n == 5
print("check_browser.py: ok")
