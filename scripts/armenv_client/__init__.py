"""Python client of armenv's LCM protocol (docs/protocol.md).

The protocol is the C++ client's and pool's, through the compiled module `armenv` (built into
build/python, or installed; docs/python_module.md): this package adds the Gymnasium envs, the
spec's numpy view and the learners' helpers, with Debian's numpy and PyYAML. With Gymnasium
installed, ArmEnv is a gymnasium.Env, VectorArmEnv a gymnasium.vector.VectorEnv, and
armenv/Reach-v0, armenv/Track-v0 and the goal envs (armenv/Reach-v1, armenv/ReachDense-v1,
...; goal.py) are registered.

    from armenv_client import ArmEnv
    env = ArmEnv("demo", url="udpm://239.255.76.67:7667?ttl=0")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""
from .client import (Box, Client, Lcm, Pool, ProtocolError, RequestError, Spec, TimeoutError_,
                     derive_env_seed)
from .env import HAVE_GYMNASIUM, ArmEnv, AutoresetMode, VectorArmEnv, discover_servers
from .goal import goal_distance, goal_reward

if HAVE_GYMNASIUM:
    from .registration import register as _register
    _register()

__all__ = ["Lcm", "Client", "RequestError", "TimeoutError_", "ProtocolError", "Spec", "Box",
           "ArmEnv", "VectorArmEnv", "AutoresetMode", "HAVE_GYMNASIUM", "derive_env_seed",
           "discover_servers", "Pool", "goal_distance", "goal_reward"]
