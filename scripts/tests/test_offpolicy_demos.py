"""pytest for the off-policy learners' demonstrations (offpolicy.py's --demos and --bc-weight,
Nair et al. 2018) on the desk arm's lift in process (backend="local"; skipped without the
compiled module armenv or python3-torch).

Properties: the scripted policy acting through the goal env's Dict observations lifts the cube
(the flat observation it reads is rebuilt exactly); the demonstrations' env steps count in the
budget and fill the replay buffer before the learner acts; the Q filter keeps exactly the
demonstrations the critic values above the policy's action; the cloning term pulls the
policy's deterministic action onto a demonstrated one; bad flags are one-line refusals."""
import os
import sys

import numpy as np
import pytest

from conftest import ROOT, require_module

torch = pytest.importorskip("torch", reason="python3-torch not installed (apt-get install "
                            "python3-torch): the learners need it")
require_module()
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, os.path.join(ROOT, "scripts", "agents"))
import demos  # noqa: E402
import offpolicy as op  # noqa: E402
import sac_her  # noqa: E402
from armenv_client import VectorArmEnv  # noqa: E402

torch.set_num_threads(1)
DESK = os.path.join(ROOT, "mjcf", "models", "desk_arm6_gripper.xml")
NUM_ENVS = 4
# the scripted lift succeeds 1.00 over 100 episodes (docs/env.md); of 4 here at least 3
DEMO_SUCCESS_MIN = 0.75


def lift_env(mode="ee_delta_pos"):
    return VectorArmEnv(num_envs=NUM_ENVS, mode=mode, backend="local", model=DESK, task="lift",
                        reward="sparse", num_threads=1)


def test_the_dict_observation_rebuilds_the_flat_one_exactly():
    env = lift_env()
    try:
        obs, _ = env.reset(seed=3)
        demo = demos.DemoPolicy(env, NUM_ENVS)
        flat = np.zeros((NUM_ENVS, env.server_spec.obs_dim))
        flat[:, demo.layout.observation] = obs["observation"]
        flat[:, demo.layout.desired] = obs["desired_goal"]
        np.testing.assert_array_equal(demo.layout.split(flat)["observation"],
                                      obs["observation"])
        np.testing.assert_array_equal(env.server_spec.field(flat, "object_pos"),
                                      obs["achieved_goal"])
    finally:
        env.close()


def test_demonstrations_lift_and_fill_the_buffer_first(tmp_path):
    env = lift_env()
    cfg = op.default_config()
    steps = 50 * NUM_ENVS  # one episode per env (the lift's 50 steps)
    cfg.update(total_steps=steps, buffer_size=10000, batch_size=64, hidden=[32, 32],
               learning_starts=10 ** 6, demos=NUM_ENVS, bc_weight=1.0, seed=5, log_every=10 ** 6)
    lines = []
    _, _, summary = op.train(sac_her.SAC, env, cfg, None, "sac_her", log=lines.append)
    assert summary["env_steps"] == steps
    assert summary["demos"] == NUM_ENVS
    assert summary["demo_success"] >= DEMO_SUCCESS_MIN, summary
    assert any("%d demonstrations" % NUM_ENVS in s for s in lines), lines


def test_the_q_filter_keeps_the_demonstrations_valued_above_the_policy():
    torch.manual_seed(0)
    actor = op.SquashedGaussianActor(3, [16], 2)
    x = torch.randn(64, 3)
    a = torch.rand(64, 2) * 2 - 1
    pi = actor(x, deterministic=True)[0].detach()

    # a critic valuing actions by closeness to a fixed point: the filter keeps exactly the
    # demonstrations closer to it than the policy's action
    point = torch.tensor([0.3, -0.2])

    def value(xx, aa):
        return -((aa - point) ** 2).sum(-1)

    keep = (value(x, a) > value(x, pi)).float()
    assert 0 < keep.sum() < 64  # both kinds present, or the test could not fail
    want = (keep * ((pi - a) ** 2).sum(-1)).mean()
    got = demos.q_filtered_bc(actor, value, {"x": x, "a": a}, 1.0)
    assert torch.allclose(got, want)
    # a critic preferring the policy everywhere clones nothing
    assert demos.q_filtered_bc(actor, lambda xx, aa: -((aa - pi) ** 2).sum(-1),
                            {"x": x, "a": a}, 1.0).item() == 0.0


def test_the_cloning_term_pulls_the_policy_onto_the_demonstration():
    torch.manual_seed(0)
    actor = op.SquashedGaussianActor(3, [32], 2)
    opt = torch.optim.Adam(actor.parameters(), lr=1e-2)
    x = torch.randn(32, 3)
    a = torch.full((32, 2), 0.5)
    demo = {"x": x, "a": a}

    def value(xx, aa):  # the demonstrated action is the best one
        return -((aa - 0.5) ** 2).sum(-1)

    first = demos.q_filtered_bc(actor, value, demo, 1.0).item()
    for _ in range(300):
        loss = demos.q_filtered_bc(actor, value, demo, 1.0)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert first > 0.05
    assert demos.q_filtered_bc(actor, value, demo, 1.0).item() < 0.01 * first


def run_main(argv, capsys):
    rc = op.main("sac_her", sac_her.SAC, "test", argv=argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("argv,word", [
    (["--bc-weight", "1"], "--bc-weight 1 clones demonstrations: give --demos N"),
    (["--demos", "-1"], "--demos and --bc-weight must be >= 0"),
    (["--demos", "4", "--mode", "ee_delta_cyl"],
     "--demos: the scripted policy acts in ee_delta_pos, not 'ee_delta_cyl'"),
])
def test_bad_demonstration_flags_are_one_line_refusals(argv, word, tmp_path, capsys):
    rc, _, err = run_main(["--backend", "local", "--model", DESK, "--task", "lift", "--reward",
                           "sparse", "--envs", "2", "--total-steps", "100",
                           "--out", str(tmp_path)] + argv, capsys)
    assert rc == 1 and word in err and err.count("\n") == 1, err
