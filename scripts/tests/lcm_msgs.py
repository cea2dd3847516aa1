"""Finds the lcm-gen -p classes (armenv_msgs) in the build tree and imports them: for the tests
that play a server or read logs (the client itself speaks through the compiled module)."""
import os
import sys


def _add_path():
    candidates = []
    if os.environ.get("ARMENV_LCM_PYTHON"):
        candidates.append(os.environ["ARMENV_LCM_PYTHON"])
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    build = os.environ.get("ARMENV_BUILD_DIR", os.path.join(root, "build"))
    candidates.append(os.path.join(build, "python"))
    for c in candidates:
        if os.path.isfile(os.path.join(c, "armenv_msgs", "__init__.py")):
            if c not in sys.path:
                sys.path.insert(0, c)
            return
    raise ImportError("armenv_msgs not found in %s: build the project first (scripts/build.sh) "
                      "or set ARMENV_LCM_PYTHON" % candidates)


_add_path()
import armenv_msgs  # noqa: E402
from armenv_msgs import (announce_t, batch_reply_t, image_reply_t, image_request_t,  # noqa
                         observe_request_t, reset_request_t, spec_reply_t, spec_request_t,
                         status_reply_t, status_request_t, step_request_t)
