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
"""
import gymnasium

IDS = {"armenv/Reach-v0": "reach", "armenv/Track-v0": "track"}


def register():
    """() => the ids registered with Gymnasium (a second call changes nothing)."""
    for env_id, task in IDS.items():
        if env_id in gymnasium.envs.registry:
            continue
        gymnasium.register(id=env_id, entry_point="armenv_client.env:ArmEnv",
                           vector_entry_point="armenv_client.env:VectorArmEnv",
                           kwargs={"task": task})
