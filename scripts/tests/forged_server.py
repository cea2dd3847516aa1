"""A hostile peer for scripts/tests.d/40-net.sh: takes a real server's spec (argv[1]) and answers
requests under another name (argv[2]) itself, every reset with an OK reply of zero envs, for at
most argv[3] seconds. `armenv agent --name <argv[2]>` must report a protocol error and exit 1
(it used to segfault)."""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from armenv_client import Client, Lcm  # noqa: E402
import lcm_msgs as m  # noqa: E402 (it plays the server: lcm-gen's classes, not the client's)


def main():
    real_name, name, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    lcm = Lcm()
    full = Client(lcm, real_name, timeout_ms=200, attempts=50).spec()
    spec = full.raw

    def on_spec(channel, data):
        r = m.spec_request_t.decode(data)
        s = m.spec_reply_t()
        for k, v in vars(spec).items():
            setattr(s, k, v)
        s.status, s.message = 0, ""
        s.client_id, s.request_id, s.server_name = r.client_id, r.request_id, name
        lcm.publish("ARMENV/%s/SPEC_REPLY" % name, s.encode())

    def on_reset(channel, data):
        r = m.reset_request_t.decode(data)
        b = m.batch_reply_t()
        b.client_id, b.request_id = r.client_id, r.request_id
        b.kind, b.status, b.num_envs, b.obs_dim = m.batch_reply_t.KIND_RESET, 0, 0, full.obs_dim
        b.incarnation_id, b.spec_hash = spec.incarnation_id, spec.spec_hash
        lcm.publish("ARMENV/%s/REPLY" % name, b.encode())
    lcm.subscribe("ARMENV/%s/SPEC_REQUEST" % name, on_spec)
    lcm.subscribe("ARMENV/%s/RESET" % name, on_reset)
    print("forger: answering as %s" % name, flush=True)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        lcm.handle_timeout(50)


if __name__ == "__main__":
    main()
