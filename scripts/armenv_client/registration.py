"""Gymnasium ids of armenv (imported by armenv_client when Gymnasium is installed):

    gymnasium.make("armenv/Reach-v0", server="demo", mode="normalized_position")
    gymnasium.make_vec("armenv/Reach-v0", num_envs=8, vectorization_mode="vector_entry_point",
                       server="demo")
    gymnasium.make_vec("armenv/Reach-v0", num_envs=32, vectorization_mode="vector_entry_point",
                       servers=["arm0", "arm1"])   # a pool over two servers

Each id is ArmEnv / VectorArmEnv with its task fixed; kwargs are theirs (server: the server's
name, None for the first announced server with that task; mode: a mode of the server's spec,
default the first of normalized_position, normalized_torque, position, torque; url / lcm;
env_id; auth_key / auth_key_file for a server started with --auth-key-file). Episode length is the server's (--max-episode-steps), so no TimeLimit is added.

The goal envs (Gymnasium-Robotics' Fetch convention: Dict observations, compute_reward; the
client's goal.py) fix the reward kind too; an id whose spaces change gets a new version, so
armenv/Reach-v0 keeps the flat layout and armenv/Reach-v1 is reach's goal env. At connect the env
checks that the server serves that task with that reward and otherwise says what to start, e.g.
"armenv serve --model MJCF --task reach --reward sparse":

    armenv/Reach-v1, armenv/ReachDense-v1               task reach, sparse / dense
    armenv/Push-v0, armenv/PushDense-v0                 task push
    armenv/PickAndPlace-v0, armenv/PickAndPlaceDense-v0 task pick_place
    armenv/Lift-v0, armenv/LiftDense-v0                 task lift
"""
import gymnasium

# id => the kwargs it fixes
IDS = {"armenv/Reach-v0": {"task": "reach"}, "armenv/Track-v0": {"task": "track"}}
# the goal envs: (name, version, task) => the sparse id NAME-vV and the dense NAMEDense-vV
GOAL_IDS = (("Reach", 1, "reach"), ("Push", 0, "push"), ("PickAndPlace", 0, "pick_place"),
            ("Lift", 0, "lift"))
for _name, _version, _task in GOAL_IDS:
    IDS["armenv/%s-v%d" % (_name, _version)] = {"task": _task, "reward": "sparse"}
    IDS["armenv/%sDense-v%d" % (_name, _version)] = {"task": _task, "reward": "dense"}


def register():
    """() => the ids registered with Gymnasium (a second call changes nothing)."""
    for env_id, kwargs in IDS.items():
        if env_id in gymnasium.envs.registry:
            continue
        gymnasium.register(id=env_id, entry_point="armenv_client.env:ArmEnv",
                           vector_entry_point="armenv_client.env:VectorArmEnv",
                           kwargs=dict(kwargs))
