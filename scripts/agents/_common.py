"""Shared set-up of the example agents: find the client package and check for numpy."""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
try:
    import numpy  # noqa: F401
except ImportError:
    sys.exit("numpy missing: run with /usr/bin/python3 (apt-get install python3-numpy)")


def parser(description):
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--server", default=None,
                   help="server name (default: the first heard on ARMENV_ANNOUNCE)")
    p.add_argument("--url", default=None, help="LCM URL (default: $LCM_DEFAULT_URL)")
    p.add_argument("--envs", type=int, default=None, help="envs to use (default: all)")
    p.add_argument("--seed", type=int, default=0)
    return p
