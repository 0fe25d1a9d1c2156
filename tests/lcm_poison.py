#!/usr/bin/env python3
"""lcm_poison.py GROUP PORT CHANNEL OFFSET [COUNT]: a malformed copy of a real message.

Waits (up to 3 s) for one LCM datagram on CHANNEL from the udpm group GROUP:PORT, writes -1 into
the big-endian int32 at byte OFFSET of its payload (a string's length: 17 is sim_status_t's
`model`, 28 bushing_loads_t's first `name`), and publishes COUNT (default 3) copies on the same
channel. lcm 1.3.1's generated decoders malloc such a length as a huge size and then copy into
the NULL they get back: a program that decodes it unchecked crashes. Only for use inside a
private network namespace (tools/netns.sh): multicast TTL 0, loopback only.
Exit 0 when sent, 1 when no datagram came.
"""
import socket
import struct
import sys
import time

MAGIC_SHORT = 0x4C433032  # "LC02": a message in one datagram


def main():
    group, port, channel, offset = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
    count = int(sys.argv[5]) if len(sys.argv) > 5 else 3
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    if hasattr(socket, "SO_REUSEPORT"):
        rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    rx.bind(("", port))
    mreq = struct.pack("4s4s", socket.inet_aton(group), socket.inet_aton("0.0.0.0"))
    rx.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
    rx.settimeout(0.2)
    end = time.monotonic() + 3.0
    payload = None
    while time.monotonic() < end and payload is None:
        try:
            data = rx.recv(65536)
        except socket.timeout:
            continue
        if len(data) < 8 or struct.unpack(">I", data[:4])[0] != MAGIC_SHORT:
            continue
        nul = data.find(b"\0", 8)
        if nul < 0 or data[8:nul].decode("latin-1") != channel:
            continue
        payload = bytearray(data[nul + 1:])
    if payload is None or len(payload) < offset + 4:
        print("lcm_poison.py: no datagram on %s" % channel, file=sys.stderr)
        return 1
    payload[offset:offset + 4] = struct.pack(">i", -1)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    for seq in range(count):
        head = struct.pack(">II", MAGIC_SHORT, 0x7FFF0000 + seq) + channel.encode() + b"\0"
        tx.sendto(head + bytes(payload), (group, port))
        time.sleep(0.01)
    print("lcm_poison.py: %d copies of %s with the int32 at %d set to -1" % (count, channel, offset))
    return 0


if __name__ == "__main__":
    sys.exit(main())
