"""check_bridge.py PORT MODE: rtbush-web's bridge checks against a running server (called by
test_web_netns.sh inside the private namespace). MODE:
  refuse  (a bridge without --allow-input) ten clients at once all receive VEHICLE_STATE at the
          rate cap; a client that stops reading does not slow the others and its frames are
          dropped (counted); malformed and oversized frames close their connection and the bridge
          serves on; a valid input frame is refused and counted, and the server applies none
  input   (a bridge with --allow-input) invalid input frames are counted and not relayed; valid
          ones steer the car: left gives a positive yaw rate, right a negative one, with the
          bridge's seq"""
import math, socket, struct, sys, threading, time
sys.path.insert(0, __import__("os").path.dirname(__file__))
from wsclient import WS, drive

PORT, MODE = int(sys.argv[1]), sys.argv[2]
H = "127.0.0.1"
CAP = 60.0


def collect(ws, seconds, out):
    end = time.time() + seconds
    ws.s.settimeout(0.5)
    while time.time() < end:
        try:
            m = ws.recv_json()
        except socket.timeout:
            continue
        out.setdefault(m["type"], []).append((time.time(), m))


def newest(ws, kind, timeout=3.0):
    end = time.time() + timeout
    ws.s.settimeout(0.5)
    while time.time() < end:
        try:
            m = ws.recv_json()
        except socket.timeout:
            continue
        if m["type"] == kind:
            return m
    raise AssertionError("no %s frame in %.1f s" % (kind, timeout))


def bridge_until(ws, pred, timeout=3.0):
    """the first bridge frame for which pred holds (or the last one seen, after timeout)"""
    end = time.time() + timeout
    last = None
    while time.time() < end:
        last = newest(ws, "bridge", timeout)
        if pred(last):
            break
    return last


def refuse():
    w0 = WS(H, PORT)
    seq0 = newest(w0, "vehicle_state")["input_seq"]  # the server's last applied input (-1: none)
    # SIM_STATUS, re-encoded by the bridge with only its utime new while nothing else changed
    # (decoded only on a change: rtbush_web.c): the sim time advances, the rest is the server's
    s1 = newest(w0, "sim_status", 4)
    time.sleep(0.6)
    s2 = newest(w0, "sim_status", 4)
    print("sim_status: utime %d -> %d, state %d, model %s" % (s1["utime"], s2["utime"], s2["state"],
                                                             s2["model"]))
    assert s2["utime"] > s1["utime"], (s1, s2)
    assert s2["model"] == s1["model"] == "paper_car" and s2["state"] == s1["state"] == 2, (s1, s2)
    w0.close()
    # 1. ten clients at once
    clients = [WS(H, PORT) for _ in range(10)]
    got = [dict() for _ in clients]
    th = [threading.Thread(target=collect, args=(c, 1.5, g)) for c, g in zip(clients, got)]
    for t in th:
        t.start()
    for t in th:
        t.join()
    for i, g in enumerate(got):
        vs = g.get("vehicle_state", [])
        assert "track" in g, "client %d: no track frame" % i
        span = vs[-1][0] - vs[0][0] if len(vs) > 1 else 0
        rate = (len(vs) - 1) / span if span > 0 else 0
        print("client %d: %d VEHICLE_STATE in %.2f s (%.1f Hz), %d BUSHING_LOADS, %d TIMING" %
              (i, len(vs), span, rate, len(g.get("bushing_loads", [])), len(g.get("timing", []))))
        assert len(vs) >= 30, "client %d received %d VEHICLE_STATE in 1.5 s" % (i, len(vs))
        assert rate <= CAP * 1.15, "client %d: %.1f Hz above the cap %g" % (i, rate, CAP)
        ticks = [m["tick"] for _, m in vs]
        assert ticks == sorted(ticks) and len(set(ticks)) == len(ticks), "client %d: ticks not increasing" % i
        assert len(g.get("bushing_loads", [])) >= 15 and g["bushing_loads"][-1][1]["n"] > 0
    for c in clients:
        c.close()

    # 2. a client that stops reading: the others go on at the cap, its frames are dropped
    stalled = WS(H, PORT, rcvbuf=4096)
    reader = WS(H, PORT)
    time.sleep(0.3)
    g = {}
    collect(reader, 3.0, g)
    vs = g.get("vehicle_state", [])
    last = vs[-1][0] - vs[0][0]
    rate = (len(vs) - 1) / last
    assert rate >= 0.7 * CAP, "reader slowed to %.1f Hz by a stalled client" % rate
    # its frames are dropped once the kernel's buffers toward it are full: how soon depends on
    # the bridge's speed (a sanitizer build fills them slower), so wait for it, up to 30 s
    t_stall = time.time()
    b = bridge_until(reader, lambda m: m["dropped_slow_total"] > 0, timeout=30.0)
    print("while one client stalls: the reader got %d VEHICLE_STATE at %.1f Hz; bridge: "
          "dropped_slow_total %d after %.1f s more, clients %d" %
          (len(vs), rate, b["dropped_slow_total"], time.time() - t_stall, b["clients"]))
    assert b["dropped_slow_total"] > 0, "the stalled client's frames were not counted as dropped: %r" % b
    assert b["clients"] == 2, b
    stalled.close()

    # 3. malformed and oversized frames: each connection closed, the bridge serves on
    # (an unmasked client frame is not closed: libwebsockets 4.1 does not enforce RFC 6455's
    # client masking; its payload goes through the same checks, refused and counted below)
    w = WS(H, PORT)
    newest(w, "track")
    w.send_raw(2, drive(0.1), mask=False)
    w.close()
    cases = [
        ("reserved opcode 3", dict(opcode=3, payload=b"xx")),
        ("reserved bits set", dict(opcode=2, payload=drive(0.1), rsv=4)),
        ("oversized binary message (1 MiB declared)", dict(opcode=2, payload=b"D" * 200, declared=1 << 20)),
        ("oversized message in fragments", None),
    ]
    for name, kw in cases:
        w = WS(H, PORT)
        newest(w, "track")
        if kw is None:
            w.send_raw(2, b"D" * 40, fin=False)
            w.send_raw(0, b"D" * 40, fin=True)
        else:
            w.send_raw(**kw)
        closed = w.closed_within(3.0)
        print("%s: %s" % (name, "closed" if closed else "NOT closed"))
        assert closed, name
        w.close()
    ok = WS(H, PORT)
    newest(ok, "vehicle_state")

    # 4. input refused without --allow-input, counted; the server applied none
    for _ in range(5):
        ok.send_bin(drive(1.0))
    b = bridge_until(ok, lambda b: b["input_refused"] >= 6)
    vs = newest(ok, "vehicle_state")
    print("without --allow-input: input_refused %d, input_accepted %d, oversized %d, VEHICLE_STATE "
          "input_seq %d" % (b["input_refused"], b["input_accepted"], b["input_oversized"], vs["input_seq"]))
    assert b["allow_input"] is False and b["input_refused"] >= 6 and b["input_accepted"] == 0, b
    assert b["input_oversized"] >= 2, b
    assert vs["input_seq"] == seq0, "the server applied input: seq %d, before %d" % (vs["input_seq"], seq0)
    # a page from another site (Origin not this host) is refused at the handshake
    try:
        WS(H, PORT, origin="http://evil.example")
        raise AssertionError("a foreign Origin was accepted")
    except ConnectionError as e:
        print("foreign Origin: refused (%s)" % str(e)[:40])


def steer_for(w, steer, seconds):
    """steer (with a little throttle) until the yaw rate has steer's sign (at least 0.5 s, at most
    seconds: a loaded machine runs the server slower than real time)"""
    t0 = time.time()
    end = t0 + seconds
    yaw = []
    w.s.settimeout(0.05)
    nxt = 0
    while time.time() < end:
        if time.time() >= nxt:
            w.send_bin(drive(steer, throttle=0.2))
            nxt = time.time() + 0.02
        try:
            m = w.recv_json()
        except socket.timeout:
            continue
        if m["type"] == "vehicle_state":
            yaw.append((m["angular_velocity"][2], m["input_seq"], m["steering_wheel_angle"], m["speed"]))
            if time.time() - t0 > 0.5 and yaw[-1][0] * steer > 0.05 and yaw[-1][1] > 0:
                break
    return yaw


def allow():
    w = WS(H, PORT)
    newest(w, "track")
    bad = [b"D" + struct.pack("<dddb", math.nan, 0, 0, 1), b"D" + struct.pack("<dddb", 0, 2.0, 0, 1),
           b"D" + struct.pack("<dddb", 9.0, 0, 0, 1), b"D" + struct.pack("<dddb", 0, 0, 0, 5),
           drive(0.1)[:25], b"Z", b"C\x05"]
    for p in bad:
        w.send_bin(p)
    w.send_raw(1, b'{"steer": 1}')  # a text frame: not an input
    b = bridge_until(w, lambda b: b["input_invalid"] >= len(bad) + 1)
    print("invalid frames: input_invalid %d, input_accepted %d" % (b["input_invalid"], b["input_accepted"]))
    assert b["input_invalid"] == len(bad) + 1 and b["input_accepted"] == 0, b
    left = steer_for(w, 1.0, 6.0)
    right = steer_for(w, -1.0, 6.0)
    lr, rr = left[-1], right[-1]
    print("speed %.2f m/s, %.2f m/s" % (lr[3], rr[3]))
    print("steer +1 rad: yaw rate %.4f rad/s (input_seq %d, hand wheel %.3f); steer -1 rad: yaw rate "
          "%.4f rad/s (input_seq %d, hand wheel %.3f)" % (lr[0], lr[1], lr[2], rr[0], rr[1], rr[2]))
    assert lr[1] > 0 and rr[1] > lr[1], "the server did not apply the bridge's seq"
    assert lr[0] > 0.05, "left did not turn left: yaw rate %r" % lr[0]
    assert rr[0] < -0.05, "right did not turn right: yaw rate %r" % rr[0]
    b = bridge_until(w, lambda b: b["input_accepted"] >= rr[1])
    # every input relayed got the bridge's next seq, and the server applied the newest
    assert b["seq"] == b["input_accepted"] >= rr[1] >= 20, b


def unsigned():
    """a bridge without --key in front of a server with a key: the server refuses its input"""
    w = WS(H, PORT)
    for _ in range(20):
        w.send_bin(drive(0.5, throttle=0.1))
        time.sleep(0.02)
    b = bridge_until(w, lambda b: b["input_accepted"] >= 20)
    st = None
    end = time.time() + 4
    while time.time() < end:
        st = newest(w, "sim_status", 4)
        if st["rejected_unauthenticated"] >= 20:
            break
    vs = newest(w, "vehicle_state")
    print("unsigned input to a keyed server: bridge relayed %d, server rejected_unauthenticated %d, "
          "input_seq %d" % (b["input_accepted"], st["rejected_unauthenticated"], vs["input_seq"]))
    assert b["signed"] is False and st["rejected_unauthenticated"] >= 20, st
    assert vs["input_seq"] == -1, vs["input_seq"]


{"refuse": refuse, "input": allow, "unsigned": unsigned}[MODE]()
print("check_bridge.py %s: ok" % MODE)
