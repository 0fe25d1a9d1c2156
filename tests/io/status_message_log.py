#!/usr/bin/env python3
"""status_message_log.py IN.lcmlog OUT.lcmlog PREFIX MESSAGE: a copy of an LCM event log whose
last <PREFIX>SIM_STATUS carries MESSAGE (e.g. with quotes and backslashes, for the JSON tests of
tests/test_cli_app.sh). rtbush.sim_status_t: fingerprint (8), utime (int64), state (int8), then
the strings model, variant, scenario, message (each int32 length with its NUL, bytes, NUL)."""
import os
import struct
import sys

SYNC = 0xEDA1DA01


def main():
    src, dst, prefix, msg = sys.argv[1:5]
    b = open(src, 'rb').read()
    ev, i = [], 0
    while i < len(b):
        sync, num, ts, cl, dl = struct.unpack('>IqqII', b[i:i + 28])
        assert sync == SYNC, 'not a clean log at %d' % i
        ev.append((num, ts, b[i + 28:i + 28 + cl].decode(), b[i + 28 + cl:i + 28 + cl + dl]))
        i += 28 + cl + dl
    last = max(k for k, e in enumerate(ev) if e[2] == prefix + 'SIM_STATUS')
    num, ts, ch, data = ev[last]
    o = 8 + 8 + 1
    for _ in range(3):  # model, variant, scenario
        o += 4 + struct.unpack('>i', data[o:o + 4])[0]
    old = 4 + struct.unpack('>i', data[o:o + 4])[0]
    m = os.fsencode(msg) + b'\0'  # the bytes of argv, UTF-8 or not
    ev[last] = (num, ts, ch, data[:o] + struct.pack('>i', len(m)) + m + data[o + old:])
    with open(dst, 'wb') as f:
        for num, ts, ch, data in ev:
            f.write(struct.pack('>IqqII', SYNC, num, ts, len(ch), len(data)) + ch.encode() + data)


if __name__ == '__main__':
    main()
