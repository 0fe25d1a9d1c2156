"""lcmlog_check.py PREFIX TICKS LOG [LOG...]: LCM event logs of a server run stopped by SIGTERM
are complete up to the server's last publication (tests/reliability/test_logger_sigterm_netns.sh).

Reads every event of each log (LCM log format: sync word 0xEDA1DA01, event number, timestamp,
channel length, data length, channel, data; a truncated last event is an error). For the
server's channels under PREFIX, with TICKS the count the server printed at exit (it publishes a
VEHICLE_STATE every tick, and tick 0 once at START): each log must end, for the server, with
SIM_STATUS STOPPED "stopped by SIGTERM" and nothing after it, and the logs together must hold the
last 200 ticks TICKS-199..TICKS: the stop loses nothing. Gaps before that tail
are reported, with the ticks that no log holds, not judged: lcm-logger keeps at most 30 messages
in its LCM queue, so a logger starved of CPU for 30 ms on a busy machine drops some (two loggers
then often miss the same ones); the server's publication of every tick is tested by
test_server_rt10 and the flood test, not here. Decoding follows msgs/rtbush/*.lcm (big-endian, fingerprint first). Exit 0 or 1."""
import struct, sys

prefix, ticks, logs = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
TAIL = 200

def read(log):
    data = open(log, "rb").read()
    events, off = [], 0
    while off < len(data):
        if len(data) - off < 28:
            sys.exit("%s: truncated event header at byte %d" % (log, off))
        sync, num, ts, clen, dlen = struct.unpack(">IqqII", data[off:off + 28])
        if sync != 0xEDA1DA01:
            sys.exit("%s: bad sync word at byte %d" % (log, off))
        end = off + 28 + clen + dlen
        if end > len(data):
            sys.exit("%s: truncated event %d at byte %d" % (log, num, off))
        events.append((data[off + 28:off + 28 + clen].decode(), data[off + 28 + clen:end]))
        off = end
    return events

def status(payload):  # state and message of a sim_status_t
    state, p, strs = payload[16], 17, []
    for _ in range(4):  # model, variant, scenario, message
        n = struct.unpack(">i", payload[p:p + 4])[0]
        strs.append(payload[p + 4:p + 4 + n - 1].decode(errors="replace"))
        p += 4 + n
    return state, strs[3]

bad, seen = [], set()
for log in logs:
    mine = [(ch[len(prefix):], d) for ch, d in read(log) if ch.startswith(prefix) and
            ch[len(prefix):] in ("VEHICLE_STATE", "BUSHING_LOADS", "TIMING", "SIM_STATUS")]
    st_ticks = [struct.unpack(">q", d[16:24])[0] for ch, d in mine if ch == "VEHICLE_STATE"]
    seen.update(st_ticks)
    gaps = sorted(set(range(ticks + 1)) - set(st_ticks))
    print("  %s: %d events of the server, VEHICLE_STATE %d of %d ticks (gaps: %d%s)"
          % (log.split("/")[-1], len(mine), len(st_ticks), ticks + 1, len(gaps),
             ", first %s" % gaps[:5] if gaps else ""))
    if st_ticks and st_ticks[-1] != ticks:
        bad.append("%s: the last VEHICLE_STATE is tick %d, the server ran %d" % (log, st_ticks[-1],
                                                                                ticks))
    if not mine or mine[-1][0] != "SIM_STATUS":
        bad.append("%s: the server's last event is %s, not SIM_STATUS"
                   % (log, mine[-1][0] if mine else None))
    else:
        st, msg = status(mine[-1][1])
        print("    last event of the server: SIM_STATUS state %d, \"%s\"" % (st, msg))
        if st != 5 or msg != "stopped by SIGTERM":
            bad.append("%s: the last SIM_STATUS is state %d \"%s\", not STOPPED \"stopped by "
                       "SIGTERM\"" % (log, st, msg))
missing = sorted(set(range(ticks + 1)) - seen)
print("  all logs together: %d of the %d ticks missing%s" % (len(missing), ticks + 1,
      " (first %s; not judged)" % missing[:5] if missing else ""))
tail = [t for t in missing if t > ticks - TAIL]
if tail:
    bad.append("the last %d ticks before the stop miss %d in every log (first %s)"
               % (TAIL, len(tail), tail[:5]))

for b in bad:
    print("  FAIL: " + b)
sys.exit(1 if bad else 0)
