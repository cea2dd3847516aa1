"""Floods a stopped `armenv serve` (pid, name) with step requests so that the kernel drops
datagrams on its LCM socket, resumes it, and checks that its status reply counts the drops
(status_reply_t.socket_drops). Run by scripts/tests.d/40-net.sh inside a network namespace."""
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from armenv_client import Client, Lcm  # noqa: E402

# datagrams sent while the server is stopped: far more than a 64 KB receive buffer holds
FLOOD = 3000


def main():
    pid, name = int(sys.argv[1]), sys.argv[2]
    lcm = Lcm()
    client = Client(lcm, name, timeout_ms=200, attempts=50)
    before = client.status()
    assert before.socket_drops >= 0, "socket_drops %d: the count cannot be read" \
        % before.socket_drops
    os.kill(pid, signal.SIGSTOP)
    try:
        payload = bytes(1000)
        for _ in range(FLOOD):
            lcm.publish("ARMENV/%s/STEP" % name, payload)
    finally:
        os.kill(pid, signal.SIGCONT)
    time.sleep(0.5)
    after = client.status()
    print("socket_drops: %d before the flood, %d after %d datagrams into a stopped server"
          % (before.socket_drops, after.socket_drops, FLOOD))
    assert after.socket_drops > before.socket_drops
    client.close()


if __name__ == "__main__":
    main()
