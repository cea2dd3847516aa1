#!/usr/bin/python3
"""(lcm-logger file) => checks every armenv message in it decodes with our lcm-gen classes;
prints the count per channel. Exit 1 when a message fails to decode or none was logged, when a
spec reply speaks another protocol version than the classes', or when a batch reply's flags
(success included: protocol 5) are not one 0/1 per env.
The LCM log format: per event a sync word 0xEDA1DA01, event number (int64), timestamp
(int64), channel length (int32), data length (int32), channel, data (all big-endian)."""
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import lcm_msgs as m  # noqa: E402

TYPES = {"SPEC_REQUEST": m.spec_request_t, "SPEC_REPLY": m.spec_reply_t,
         "RESET": m.reset_request_t, "STEP": m.step_request_t, "OBSERVE": m.observe_request_t,
         "REPLY": m.batch_reply_t, "STATUS_REQUEST": m.status_request_t,
         "STATUS_REPLY": m.status_reply_t, "JOINT_STATE": m.armenv_msgs.joint_state_t,
         "IMAGE": m.image_request_t, "IMAGE_REPLY": m.image_reply_t}


def main(path):
    counts = {}
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    while pos + 28 <= len(data):
        sync, _event, _utime, clen, dlen = struct.unpack(">IqqII", data[pos:pos + 28])
        if sync != 0xEDA1DA01:
            sys.exit("lcm_log_check: bad sync word at byte %d" % pos)
        channel = data[pos + 28:pos + 28 + clen].decode()
        payload = data[pos + 28 + clen:pos + 28 + clen + dlen]
        pos += 28 + clen + dlen
        kind = "ANNOUNCE" if channel == "ARMENV_ANNOUNCE" else channel.rsplit("/", 1)[-1]
        cls = m.announce_t if kind == "ANNOUNCE" else TYPES.get(kind)
        if cls is None:
            continue
        msg = cls.decode(payload)  # raises on a mismatch
        if kind == "SPEC_REPLY" and msg.status == 0 and \
                msg.protocol_version != m.spec_reply_t.PROTOCOL_VERSION:
            sys.exit("lcm_log_check: a spec reply of protocol %d, not %d"
                     % (msg.protocol_version, m.spec_reply_t.PROTOCOL_VERSION))
        if kind == "REPLY":
            for name in ("terminated", "truncated", "diverged", "action_clipped", "success"):
                flags = getattr(msg, name)
                if len(flags) != msg.num_envs or any(f not in (0, 1) for f in flags):
                    sys.exit("lcm_log_check: a batch reply's %s is not one 0/1 per env" % name)
        counts[kind] = counts.get(kind, 0) + 1
    if not counts:
        sys.exit("lcm_log_check: no armenv message in %s" % path)
    print("lcm_log_check: decoded " + ", ".join("%s %d" % kv for kv in sorted(counts.items())))
    for needed in ("STEP", "REPLY", "ANNOUNCE", "IMAGE_REPLY"):
        if needed not in counts:
            sys.exit("lcm_log_check: no %s message logged" % needed)


if __name__ == "__main__":
    main(sys.argv[1])
