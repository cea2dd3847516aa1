"""pytest for the off-policy goal learners (scripts/agents/offpolicy.py, sac_her.py, tqc_her.py)
on a local point-mass goal env of Gymnasium-Robotics' contract (goal_pointmass.py; no server):
SAC and TQC with HER learn it to a clear success rate where the untrained policy fails; the HER
buffer's `future` relabelling (goals achieved later in the same episode, the ratio k/(k+1),
rewards the env's compute_reward, across the ring's wrap-around); a checkpoint of another task
or arm refused; a replay buffer larger than memory allows refused before allocating; the
command line's evaluation line and its one-line errors. CPU, python3-torch (skipped without)."""
import json
import os
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="python3-torch not installed (apt-get install "
                            "python3-torch): the learners need it")

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "agents"))
import goal_pointmass as pm  # noqa: E402
import offpolicy as op  # noqa: E402
import sac_her  # noqa: E402
import tqc_her  # noqa: E402

torch.set_num_threads(1)

# what "learned" means on the point mass: 100 held-out episodes of the deterministic policy
LEARNED_SUCCESS = 0.8
# the untrained policy's success must be far below it, or the test could not fail
UNTRAINED_SUCCESS_MAX = 0.3
# the observed relabel share may differ from k/(k+1) by this many binomial standard deviations
RATIO_SIGMAS = 5.0
# fitted quantiles of N(0, 1) atoms: at least this far apart, symmetric to this much
QUANTILE_GAP_MIN = 0.1
QUANTILE_SYMMETRY_TOL = 0.02


def small_config(**kw):
    cfg = op.default_config()
    cfg.update(total_steps=2000, buffer_size=50000, batch_size=128, hidden=[64, 64],
               alpha_init=0.1, learning_starts=300, log_every=1000, seed=1)
    cfg.update(kw)
    return cfg


@pytest.mark.parametrize("algo", [sac_her.SAC, tqc_her.TQC], ids=["sac", "tqc"])
def test_learns_the_point_mass_goal_env(algo, tmp_path):
    cfg = small_config()
    untrained = algo(op.InputNormalizer.dim(6, 3), 3, cfg)
    norm0 = op.InputNormalizer(6, 3)
    rate0, _ = op.evaluate(untrained.actor, norm0, pm.PointMassGoalVec(4), 100, 1234)
    assert rate0 < UNTRAINED_SUCCESS_MAX, rate0
    env = pm.PointMassGoalVec(4)
    trained, norm, summary = op.train(algo, env, cfg, out=str(tmp_path), name="t",
                                      log=lambda s: None)
    assert summary["env_steps"] == cfg["total_steps"] and env.env_steps <= cfg["total_steps"]
    assert summary["async"] is True  # the env offers step_async/step_wait
    rate, episodes = op.evaluate(trained.actor, norm, pm.PointMassGoalVec(4), 100, 1234)
    assert episodes == 100
    assert rate >= LEARNED_SUCCESS, (rate0, rate)
    for f in ("t.npz", "t_curve.csv"):
        assert os.path.isfile(os.path.join(str(tmp_path), f))


class Recorder:
    """compute_reward of the point mass, wrapped: counts the goals it was asked about."""

    def __init__(self):
        self.env = pm.PointMassGoalVec(1)
        self.calls = 0

    def __call__(self, ag, g, info):
        self.calls += len(ag)
        return self.env.compute_reward(ag, g, info)


def fill(buf, episodes, rng):
    """Episodes of varied lengths whose achieved goals are (episode, step, 0): each names where
    it was achieved. => list of (episode id, length)."""
    made = []
    for e in range(episodes):
        t_len = int(rng.integers(3, 20))
        ag2 = np.stack([np.array([e, t, 0.0]) for t in range(t_len)])
        goal = np.tile([e, -1.0, 7.0], (t_len, 1))
        obs = np.tile([e, 0, 0, 0, 0, 0], (t_len, 1)).astype(np.float32)
        obs[:, 1] = np.arange(t_len)
        buf.add_episode(obs, np.zeros((t_len, 3)), goal, obs, ag2)
        made.append((e, t_len))
    return made


@pytest.mark.parametrize("k", [4, 1])
def test_her_future_relabelling(k):
    rng = np.random.default_rng(5)
    rec = Recorder()
    # a capacity that the episodes overrun, so the ring wraps through episodes
    buf = op.HerBuffer(257, 6, 3, 3, rec, her_k=k, rng=np.random.default_rng(6))
    made = fill(buf, 60, rng)
    assert buf.size == 257
    n = 20000
    b = buf.sample(n)
    assert rec.calls == n  # every sampled reward came from the env's compute_reward
    ep = b["obs"][:, 0].astype(int)
    t = b["obs"][:, 1].astype(int)
    lengths = dict(made)
    rel = b["relabelled"]
    # the share of relabelled goals is k/(k+1)
    p = k / (k + 1.0)
    assert abs(rel.mean() - p) <= RATIO_SIGMAS * np.sqrt(p * (1 - p) / n), rel.mean()
    # a relabelled goal is an achieved goal of the same episode, at a later step (t' >= t+1:
    # the goal achieved after transition j, t <= j <= T-1)
    g = b["goal"]
    assert np.all(g[rel, 0] == ep[rel])
    assert np.all(g[rel, 1] >= t[rel]) and np.all(g[rel, 2] == 0.0)
    assert np.all(g[rel, 1] <= np.array([lengths[e] - 1 for e in ep[rel]]))
    # every later step can be drawn: the last one and the transition's own next state
    assert np.any(g[rel, 1] == t[rel]) and np.any(g[rel, 1] == [lengths[e] - 1 for e in ep[rel]])
    # a goal kept is the episode's own desired goal
    assert np.all(g[~rel] == np.stack([ep[~rel], -np.ones((~rel).sum()), 7 * np.ones(
        (~rel).sum())], axis=1))
    # every sampled transition belongs to an episode still whole from it to its end: overwritten
    # slots are never sampled (the newest episodes are the ones stored)
    assert np.all(t + buf.left[b["index"]] == np.array([lengths[e] - 1 for e in ep]))
    # rewards are compute_reward of the achieved goal after the step and the (new) goal
    ag2 = np.stack([ep, t, np.zeros(n)], axis=1)
    assert np.array_equal(b["reward"], rec.env.compute_reward(ag2, g, {}))
    # with relabelled goals the transitions whose goal is their own next achieved goal succeed
    own = rel & (g[:, 1] == t)
    assert np.all(b["reward"][own] == 0.0) and np.all(b["reward"][~rel] == -1.0)


def test_her_k0_never_relabels():
    buf = op.HerBuffer(100, 6, 3, 3, Recorder(), her_k=0, rng=np.random.default_rng(1))
    fill(buf, 5, np.random.default_rng(2))
    assert not buf.sample(2000)["relabelled"].any()


def test_buffer_larger_than_memory_is_refused_before_allocating():
    per = op.buffer_bytes_per_transition(6, 3, 3)
    available = 1000 * per
    limit = int(op.BUFFER_MEMORY_SHARE * available) // per
    assert op.check_buffer_memory(limit, 6, 3, 3, available=available) == limit * per
    with pytest.raises(op.Refused, match=r"replay buffer of %d transitions needs .* smaller "
                       r"--buffer-size \(at most %d\)" % (limit + 1, limit)):
        op.check_buffer_memory(limit + 1, 6, 3, 3, available=available)
    # against this machine's memory: 10^13 transitions cannot be allocated, and are refused by
    # the check (numpy would raise MemoryError, not Refused, had it tried)
    with pytest.raises(op.Refused, match="MemAvailable"):
        op.HerBuffer(10 ** 13, 6, 3, 3, Recorder())


class OtherTask(pm.PointMassGoalVec):
    identity = dict(pm.PointMassGoalVec.identity, task="push")


class OtherArm(pm.PointMassGoalVec):
    identity = dict(pm.PointMassGoalVec.identity, joints=["a", "b"])


def run_main(module, argv, env_cls, capsys):
    rc = op.main(module, {"sac_her": sac_her.SAC, "tqc_her": tqc_her.TQC}[module], "test",
                 argv, make_env=lambda args: env_cls(args.envs))
    out, err = capsys.readouterr()
    return rc, out, err


def test_command_line_train_eval_and_refusals(tmp_path, capsys):
    out = str(tmp_path / "run")
    rc, text, err = run_main("sac_her", ["--total-steps", "600", "--learning-starts", "300",
                                         "--hidden", "32", "32", "--buffer-size", "10000",
                                         "--envs", "3", "--seed", "2", "--out", out],
                             pm.PointMassGoalVec, capsys)
    assert rc == 0, err
    ckpt = os.path.join(out, "sac_her.npz")
    assert os.path.isfile(ckpt) and os.path.isfile(os.path.join(out, "sac_her_curve.csv"))
    rc, text, err = run_main("sac_her", ["--eval", ckpt, "--episodes", "10", "--seed", "50",
                                         "--envs", "3"], pm.PointMassGoalVec, capsys)
    assert rc == 0, err
    assert "sac_her: success rate " in text and " over 10 episodes" in text, text
    # a checkpoint of another task, or another arm: one error line, exit 1
    for cls, word in ((OtherTask, "task 'pointmass', this env has 'push'"),
                      (OtherArm, "another arm: joints None")):
        rc, text, err = run_main("sac_her", ["--eval", ckpt, "--seed", "50", "--envs", "3"],
                                 cls, capsys)
        assert rc == 1 and word in err and err.count("\n") == 1, err
    # the other learner's checkpoint
    rc, text, err = run_main("tqc_her", ["--eval", ckpt, "--seed", "50", "--envs", "3"],
                             pm.PointMassGoalVec, capsys)
    assert rc == 1 and "not of tqc_her" in err and err.count("\n") == 1, err
    # evaluation seeds overlapping the training envs' (2..4)
    rc, text, err = run_main("sac_her", ["--eval", ckpt, "--seed", "3", "--envs", "3"],
                             pm.PointMassGoalVec, capsys)
    assert rc == 1 and "overlaps the training seeds 2..4" in err and err.count("\n") == 1, err
    # not a checkpoint
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    rc, text, err = run_main("sac_her", ["--eval", str(bad), "--seed", "50"],
                             pm.PointMassGoalVec, capsys)
    assert rc == 1 and "not a checkpoint" in err and err.count("\n") == 1, err
    # a buffer larger than memory, and bad numbers
    rc, text, err = run_main("sac_her", ["--buffer-size", str(10 ** 13), "--out", out],
                             pm.PointMassGoalVec, capsys)
    assert rc == 1 and "smaller --buffer-size" in err and err.count("\n") == 1, err
    rc, text, err = run_main("sac_her", ["--her-k", "-1"], pm.PointMassGoalVec, capsys)
    assert rc == 1 and "--her-k must be >= 0" in err and err.count("\n") == 1, err


def test_quantile_huber_loss_is_the_papers():
    """TQC's loss against its definition written out element by element (Kuznetsov et al.
    2020, eq. 7 with Dabney et al. 2018's quantile Huber loss, kappa 1), and its minimiser: for
    many atoms the fitted quantiles are the atoms' quantiles at (2m-1)/(2M)."""
    rng = np.random.default_rng(3)
    z = rng.normal(size=(2, 3, 4))
    y = rng.normal(size=(3, 5))
    want = 0.0
    for n in range(2):
        total = 0.0
        for b in range(3):
            for m in range(4):
                tau = (m + 0.5) / 4
                for k in range(5):
                    u = y[b, k] - z[n, b, m]
                    h = 0.5 * u * u if abs(u) <= 1 else abs(u) - 0.5
                    total += abs(tau - (u < 0)) * h
        want += total / (3 * 4 * 5)
    got = tqc_her.quantile_huber_loss(torch.as_tensor(z), torch.as_tensor(y)).item()
    assert abs(got - want) <= 1e-12 * max(1.0, abs(want))
    # gradient descent on the loss orders the quantiles; on symmetric atoms they are symmetric
    # about the median (kappa 1 pulls them toward it, so they are not the exact quantiles)
    atoms = torch.as_tensor(rng.normal(size=1000))
    atoms = torch.cat([atoms, -atoms])[None, :]
    q = torch.zeros(1, 1, 5, dtype=torch.float64, requires_grad=True)
    opt = torch.optim.Adam([q], lr=0.05)
    for _ in range(1500):
        opt.zero_grad()
        tqc_her.quantile_huber_loss(q, atoms).backward()
        opt.step()
    q = q.detach().numpy()[0, 0]
    assert np.all(np.diff(q) > QUANTILE_GAP_MIN), q
    assert np.all(np.abs(q + q[::-1]) < QUANTILE_SYMMETRY_TOL), q


class NoAsync(pm.PointMassGoalVec):
    """The point mass without step_async/step_wait: the learner steps it on a worker thread."""
    step_async = None
    step_wait = None


def test_stepping_on_a_thread_learns_exactly_as_synchronous_stepping():
    """The updates that overlap the env's step are those synchronous stepping runs after it:
    same seed, same weights, bit for bit."""
    weights = {}
    for threaded in (True, False):
        cfg = small_config(total_steps=800, learning_starts=400, async_step=threaded)
        algo, _, summary = op.train(sac_her.SAC, NoAsync(4), cfg, log=lambda s: None)
        assert summary["stepping"] == ("thread" if threaded else "sync")
        assert summary["updates"] > 0
        weights[threaded] = [p.detach().clone() for p in algo.actor.parameters()]
    assert all(torch.equal(a, b) for a, b in zip(weights[True], weights[False]))


def test_reference_blas_is_named_in_a_warning(tmp_path):
    line = "7f00-7f01 r-xp 00000000 08:01 123 %s\n"
    netlib, openblas = tmp_path / "netlib", tmp_path / "openblas"
    netlib.write_text(line % "/usr/lib/x86_64-linux-gnu/blas/libblas.so.3.11.0")
    openblas.write_text(line % "/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3")
    assert "reference BLAS" in op.blas_warning(str(netlib))
    assert op.blas_warning(str(openblas)) is None


def test_max_wall_stops_training_early_and_checkpoints(tmp_path, capsys):
    """--max-wall-s (a shared machine's deadline): training stops between two vector steps once
    the wall time passes the cap, short of --total-steps, and still writes its checkpoint, curve
    and summary (saying what stopped it); a cap <= 0 is refused."""
    out = str(tmp_path / "run")
    rc, text, err = run_main("sac_her", ["--total-steps", "10000000", "--max-wall-s", "1.5",
                                         "--learning-starts", "100", "--hidden", "16", "16",
                                         "--buffer-size", "100000", "--envs", "2", "--out",
                                         out], pm.PointMassGoalVec, capsys)
    assert rc == 0, err
    assert "stopped by --max-wall-s 1.5 of --total-steps 10000000" in text, text
    with open(os.path.join(out, "sac_her_summary.json")) as f:
        summary = json.load(f)
    assert summary["stopped_by"] == "max_wall_s"
    assert 0 < summary["env_steps"] < 10000000
    for f in ("sac_her.npz", "sac_her_curve.csv"):
        assert os.path.isfile(os.path.join(out, f))
    # the curve's last row is the last step trained
    with open(os.path.join(out, "sac_her_curve.csv")) as f:
        assert int(f.read().strip().splitlines()[-1].split(",")[0]) == summary["env_steps"]
    rc, text, err = run_main("sac_her", ["--max-wall-s", "0", "--out", out],
                             pm.PointMassGoalVec, capsys)
    assert rc == 1 and "--max-wall-s must be > 0" in err and err.count("\n") == 1, err
