"""Python client of armenv's LCM protocol (docs/protocol.md).

Uses only Debian's python3 packages: LCM through ctypes over liblcm.so.1 (lcm_create,
lcm_publish, lcm_subscribe, lcm_handle_timeout), the message classes lcm-gen -p writes into
build/python at build time, and numpy. With Gymnasium installed, ArmEnv is a gymnasium.Env,
VectorArmEnv a gymnasium.vector.VectorEnv, and armenv/Reach-v0, armenv/Track-v0 and the goal
envs (armenv/Reach-v1, armenv/ReachDense-v1, ...; goal.py) are registered.

    from armenv_client import ArmEnv
    env = ArmEnv("demo", url="udpm://239.255.76.67:7667?ttl=0")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""
from .lcm_ctypes import Lcm
from .client import Client, RequestError, TimeoutError_, Spec, Box, derive_env_seed
from .env import HAVE_GYMNASIUM, ArmEnv, AutoresetMode, VectorArmEnv, discover_servers
from .pool import Pool
from .goal import goal_distance, goal_reward

if HAVE_GYMNASIUM:
    from .registration import register as _register
    _register()

__all__ = ["Lcm", "Client", "RequestError", "TimeoutError_", "Spec", "Box", "ArmEnv",
           "VectorArmEnv", "AutoresetMode", "HAVE_GYMNASIUM", "derive_env_seed",
           "discover_servers", "Pool", "goal_distance", "goal_reward"]
