#!/usr/bin/env python3
"""check_bmp.py FILE.bmp [MIN_CAR_PIXELS]: inspects an rtbush-drive screenshot (24- or 32-bit
uncompressed/bitfields BMP as SDL_SaveBMP writes it). Prints the size, the number of pixels that
differ from the background and of the car's colour; exits 1 when the image is blank (fewer
than 5 % non-background pixels) or the car is missing (fewer than MIN_CAR_PIXELS, default 100)."""
import struct, sys

BG = (24, 26, 32)      # rtbush_drive.c BG_R, BG_G, BG_B
CAR = (255, 176, 0)    # CAR_R, CAR_G, CAR_B

data = open(sys.argv[1], "rb").read()
min_car = int(sys.argv[2]) if len(sys.argv) > 2 else 100
assert data[:2] == b"BM", "not a BMP"
off = struct.unpack_from("<I", data, 10)[0]
w, h = struct.unpack_from("<ii", data, 18)
bpp = struct.unpack_from("<H", data, 28)[0]
assert bpp in (24, 32), "bpp %d" % bpp
bypp = bpp // 8
stride = (w * bypp + 3) & ~3
ah = abs(h)
bg = car = 0
for row in range(ah):
    base = off + row * stride
    line = data[base:base + w * bypp]
    for i in range(0, w * bypp, bypp):
        px = (line[i + 2], line[i + 1], line[i])
        if px == BG:
            bg += 1
        elif px == CAR:
            car += 1
total = w * ah
nonbg = total - bg
print("screenshot %dx%d, %d bpp: %d non-background pixels (%.1f %%), %d car pixels"
      % (w, ah, bpp, nonbg, 100.0 * nonbg / total, car))
if nonbg < 0.05 * total:
    print("blank screenshot"); sys.exit(1)
if car < min_car:
    print("car not drawn"); sys.exit(1)
