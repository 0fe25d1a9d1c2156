"""alloc_clients.py PORT PID SECONDS [slow]: the WebSocket clients of tools/web_alloc.sh. Two
clients read everything rtbush-web sends (with "slow": a third with a 4 KiB receive buffer that
reads one frame every 50 ms, so that the bridge's writes to it are cut short by the kernel); after
1.5 s of warm-up the bridge's allocation counter is armed (SIGUSR1 to PID), the frames each client
receives are counted for SECONDS, and the counter is disarmed. Prints one JSON line."""
import json, os, signal, sys, threading, time
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from wsclient import WS

port, pid, secs = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
slow = len(sys.argv) > 4 and sys.argv[4] == "slow"
counting = threading.Event()
stop = threading.Event()
counts = {}


def reader(name, rcvbuf=None, pause=0.0):
    ws = WS("127.0.0.1", port, rcvbuf=rcvbuf)
    n = 0
    while not stop.is_set():
        try:
            ws.recv()
        except Exception:
            break
        if counting.is_set():
            n += 1
        if pause:
            time.sleep(pause)
    counts[name] = n
    ws.close()


th = [threading.Thread(target=reader, args=("fast%d" % i,)) for i in range(2)]
if slow:
    th.append(threading.Thread(target=reader, args=("slow", 4096, 0.05)))
for t in th:
    t.start()
time.sleep(1.5)
os.kill(pid, signal.SIGUSR1)
counting.set()
time.sleep(secs)
counting.clear()
os.kill(pid, signal.SIGUSR1)
stop.set()
for t in th:
    t.join(timeout=5)
print(json.dumps({"frames": counts, "seconds": secs}))
