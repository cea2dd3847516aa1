#!/usr/bin/python3
"""PPO on armenv's reach task over LCM (Debian's python3-torch, CPU, one process).

Trains a Gaussian MLP policy with the clipped surrogate objective, GAE(lambda) and a separate
value network through the vector env of armenv_client (N envs of one `armenv serve`). By default
(--policy env-cylindrical) the policy's three values go to the env's own ee_delta_cyl mode: a
tool move in radius, turn and height about the base's vertical axis, which the env's IK turns
into joint targets; the reward is the task's own, shaping included (progress_weight,
success_reward in ppo_reach_env_modes.yaml). Nothing of the arm's kinematics is on this side.
Saves a checkpoint, a CSV and a PNG learning curve (episodic return and success rate against
env steps), and with --eval CHECKPOINT runs the deterministic policy (the Gaussian's mean;
--sample draws from it, seeded by --seed) on fresh targets and prints `success rate X over N
episodes`.

Autoreset is the server's NEXT_STEP: the step after an episode's last step is a reset step
whose action is ignored; those steps are masked out of the training data.

    armenv serve --model mjcf/models/paper_arm5.xml \\
        --config scripts/agents/ppo_reach_env_modes.yaml \\
        --controllers scripts/agents/ppo_reach_controllers.yaml \\
        --envs 16 --task reach --name reach &
    ppo_reach.py --server reach --total-steps 1000000 --out build/ppo
    ppo_reach.py --server reach --eval build/ppo/ppo_reach.npz --episodes 100 --seed 7
"""
import csv
import json
import math
import os
import sys
import time
import zipfile

import numpy as np

import _common

try:
    import torch
    from torch import nn
except ImportError:
    sys.exit("ppo_reach: python3-torch missing: apt-get install python3-torch "
             "(run with /usr/bin/python3)")

# Gymnasium where the user keeps it (the client is a gymnasium.vector.VectorEnv when it imports)
if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
from armenv_client import VectorArmEnv  # noqa: E402
from armenv_client.cli import add_backend_arguments, check_backend_arguments, env_kwargs  # noqa
from armenv_client.env import HAVE_GYMNASIUM  # noqa: E402

# version 4: a NumPy .npz archive (arrays only, read with allow_pickle=False) holding the
# networks' tensors, the observation statistics and the arrays below, and one JSON document
# with the rest: a format that cannot hold code. Versions 2 and 3 were torch.save pickles, which
# run code on load (torch 1.13's weights_only unpickler is not a boundary to rely on), and are
# refused.
CHECKPOINT_VERSION = 4
READABLE_VERSIONS = (4,)
# the checkpoint's keys that hold arrays (float64 arrays in the archive)
ARRAY_KEYS = ("action_low", "action_high", "train_targets")
# the most a checkpoint's archive may unpack to, bytes (the networks are a few MB)
CHECKPOINT_MAX_BYTES = 256 << 20
POLICIES = ("env-cylindrical", "env-cartesian", "delta", "residual", "absolute")
# the policies whose action is one of the env's own Cartesian modes (the env's IK turns it into
# joint targets; nothing of the arm's kinematics on this side): a tool move (3 values)
ENV_MODES = {"env-cylindrical": "ee_delta_cyl", "env-cartesian": "ee_delta_pos"}
TOOL_MOVES = tuple(ENV_MODES)
# the joint-space policies (normalized_position): --delta-scale is delta's rad per unit action
DEFAULT_DELTA_SCALE = 0.25
# policies of earlier versions that turned tool moves into joint targets on this side, with a
# kinematic chain of their own (arm_chain.py, removed with them); their checkpoints are refused
REMOVED_POLICIES = ("cylindrical", "cartesian")
# the training flags a checkpoint records
TRAIN_SETTINGS = ("total_steps", "num_steps", "epochs", "minibatches", "lr", "gamma", "lam",
                  "clip", "ent_coef", "vf_coef", "max_grad_norm", "log_std_min", "log_std_init")


# ---------------------------------------------------------------------------------------------
# the env: [-1, 1] actions, Gymnasium VectorEnv API, NEXT_STEP autoreset

class Layout:
    """What the learner needs of the server's spec: observation fields, the position bounds
    that the normalised actions map onto (-1 -> low, 1 -> high), sizes."""

    def __init__(self, spec):
        self.spec = spec
        _, self.low, self.high = spec.modes["position"]
        self.action_dim = spec.action_dim
        self.obs_dim = spec.obs_dim

    def field(self, obs, name):
        return self.spec.field(obs, name)


def make_env(args, num_envs):
    """(args, envs) => (gymnasium VectorEnv of the server's reach envs in the policy's mode
    (ENV_MODES, else normalized_position), NEXT_STEP autoreset; its Layout)."""
    try:
        kw = env_kwargs(args)  # --server NAME, or --backend local --model MJCF
        kw.setdefault("task", "reach")
        env = VectorArmEnv(num_envs=num_envs,
                           mode=ENV_MODES.get(args.policy, "normalized_position"), **kw)
    except (ValueError, RuntimeError) as e:
        raise SystemExit("ppo_reach: %s" % e)
    lay = Layout(env.server_spec)
    if "target" not in lay.spec.obs_fields or lay.spec.obs_fields["target"][1] != 3:
        raise SystemExit("ppo_reach: the server's task is %r, not reach (serve --task reach)"
                         % lay.spec.task)
    return env, lay


# ---------------------------------------------------------------------------------------------
# features, normalisation, networks

def hold_action(lay, obs, policy):
    """(env, obs (N, obs_dim), policy) => the base the network's output is added to: for a
    residual policy the normalised action that targets the current joint positions (N,
    action_dim); zeros (N, policy_dim) for the others."""
    if policy != "residual":
        return np.zeros((obs.shape[0], policy_dim(lay, policy)), dtype=np.float32)
    q = lay.field(obs, "qpos")[:, :lay.action_dim]
    return np.clip(2.0 * (q - lay.low) / (lay.high - lay.low) - 1.0, -1.0, 1.0).astype(
        np.float32)


def policy_dim(lay, policy):
    """The policy's action size: a tool move (3) for the env's Cartesian modes, a value per
    joint otherwise."""
    return 3 if policy in TOOL_MOVES else lay.action_dim


def env_action(lay, obs, a, policy, delta_scale):
    """(env, obs (N, obs_dim), the policy's sample a (N, policy_dim)) => the action sent.
    env-cylindrical/env-cartesian: clip(a, -1, 1), in the env's own Cartesian mode.
    absolute/residual: a itself, a normalised position target (the client clips it to [-1, 1]).
    delta: the joint target q + delta_scale * clip(a, -1, 1) rad, clipped to the joint range,
    normalised; a = 0 holds the current pose."""
    if policy in ENV_MODES:
        return np.clip(a, -1.0, 1.0)  # the env's Cartesian mode takes it as it is
    if policy != "delta":
        return a
    q = lay.field(obs, "qpos")[:, :lay.action_dim]
    target = np.clip(q + delta_scale * np.clip(a, -1.0, 1.0), lay.low, lay.high)
    return np.clip(2.0 * (target - lay.low) / (lay.high - lay.low) - 1.0, -1.0, 1.0).astype(
        np.float32)


FEATURES = ("obs+delta", "obs+delta+sincos", "obs+delta+sincos+cyl")
CYL_UNIT = 0.2  # m and rad: the unit of the clipped cylindrical offset feature


def cylindrical_error(tool, target):
    """(tool positions (N, 3), targets (N, 3)) => (N, 3): the target's offset from the tool in
    cylindrical coordinates about the world's z axis (the base's axis for the arms armenv
    generates): radius m, azimuth rad in [-pi, pi) (the short way round), height m."""
    dr = np.hypot(target[:, 0], target[:, 1]) - np.hypot(tool[:, 0], tool[:, 1])
    dphi = np.arctan2(target[:, 1], target[:, 0]) - np.arctan2(tool[:, 1], tool[:, 0])
    dphi = (dphi + np.pi) % (2 * np.pi) - np.pi
    return np.stack([dr, dphi, target[:, 2] - tool[:, 2]], axis=1)


def features(lay, obs, kind="obs+delta"):
    """(env, obs (N, obs_dim), kind) => the policy's input: the observation and target -
    ee_pos; obs+delta+sincos adds sin and cos of the joint angles (continuous in the angle
    where the raw angle of a full-turn joint jumps); +cyl adds the target's offset from the tool
    in cylindrical coordinates about the world's z axis (radius m, azimuth rad, height m), raw and
    in units of CYL_UNIT clipped to [-1, 1] (near the target the raw offset is a small fraction of
    its spread over the workspace, which the observation normalisation divides by)."""
    tool, target = lay.field(obs, "ee_pos"), lay.field(obs, "target")
    parts = [obs, target - tool]
    if kind.startswith("obs+delta+sincos"):
        q = lay.field(obs, "qpos")[:, :lay.action_dim]
        parts += [np.sin(q), np.cos(q)]
    if kind.endswith("+cyl"):
        cyl = cylindrical_error(tool, target)
        parts += [cyl, np.clip(cyl / CYL_UNIT, -1.0, 1.0)]
    return np.concatenate(parts, axis=1)


def feature_dim(obs_dim, action_dim, kind):
    return (obs_dim + 3 + (2 * action_dim if kind.startswith("obs+delta+sincos") else 0) +
            (6 if kind.endswith("+cyl") else 0))


class RunningMeanStd:
    """Running mean and variance (parallel algorithm), for observations and returns."""

    def __init__(self, shape):
        self.mean = np.zeros(shape)
        self.var = np.ones(shape)
        self.count = 1e-4

    def update(self, x):
        batch_mean, batch_var, n = x.mean(axis=0), x.var(axis=0), x.shape[0]
        delta = batch_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta ** 2 * self.count * n / total
        self.var = m2 / total
        self.count = total

    def state(self):
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load(self, s):
        self.mean, self.var, self.count = np.asarray(s["mean"]), np.asarray(s["var"]), s["count"]


class ObsNormalizer:
    def __init__(self, dim, clip=10.0):
        self.rms = RunningMeanStd(dim)
        self.clip = clip

    def __call__(self, x, update):
        if update:
            self.rms.update(x)
        return np.clip((x - self.rms.mean) / np.sqrt(self.rms.var + 1e-8), -self.clip, self.clip)


class RewardScaler:
    """Divides rewards by the running std of the discounted return (per env, reset at episode
    ends), so the value targets stay O(1) whatever the reward's units."""

    def __init__(self, num_envs, gamma):
        self.rms = RunningMeanStd(())
        self.ret = np.zeros(num_envs)
        self.gamma = gamma

    def __call__(self, reward, done):
        self.ret = self.ret * self.gamma + reward
        self.rms.update(self.ret)
        self.ret[done] = 0.0
        return reward / np.sqrt(self.rms.var + 1e-8)


def layer(n_in, n_out, gain=math.sqrt(2)):
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, gain)
    nn.init.zeros_(lin.bias)
    return lin


class ActorCritic(nn.Module):
    def __init__(self, obs_dim, action_dim, hidden, log_std_init, log_std_min=None):
        super().__init__()
        self.log_std_min = log_std_min  # exploration floor (training only; None: none)
        self.actor = nn.Sequential(layer(obs_dim, hidden), nn.Tanh(), layer(hidden, hidden),
                                   nn.Tanh(), layer(hidden, action_dim, 0.01))
        self.critic = nn.Sequential(layer(obs_dim, hidden), nn.Tanh(), layer(hidden, hidden),
                                    nn.Tanh(), layer(hidden, 1, 1.0))
        self.log_std = nn.Parameter(torch.full((action_dim,), float(log_std_init)))

    def value(self, x):
        return self.critic(x).squeeze(-1)

    def dist(self, x, base):
        # the mean is relative to `base`: the normalised action that holds the current pose
        # (residual policy) or zeros (absolute policy)
        mean = base + self.actor(x)
        log_std = self.log_std
        if self.log_std_min is not None:
            log_std = log_std.clamp(min=self.log_std_min)
        return torch.distributions.Normal(mean, log_std.exp().expand_as(mean))


# ---------------------------------------------------------------------------------------------
# training

def gae(rewards, values, next_values, terminated, done, gamma, lam):
    """(T, N) arrays => advantages (T, N). next_values[t] is V(obs after step t); a terminated
    step does not bootstrap, a done step (terminated or truncated) ends the GAE chain. Reset
    steps (masked out later) cannot leak into the step before them: that step is done."""
    T = rewards.shape[0]
    adv = np.zeros_like(rewards)
    last = np.zeros(rewards.shape[1])
    for t in reversed(range(T)):
        delta = rewards[t] + gamma * next_values[t] * (1.0 - terminated[t]) - values[t]
        last = delta + gamma * lam * (1.0 - done[t]) * last
        adv[t] = last
    return adv


class Curve:
    """Episode statistics against env steps: the CSV and PNG learning curve."""

    def __init__(self, window):
        self.window = window
        self.rows = []  # (env steps, mean return, success rate, episodes)
        self.returns, self.successes = [], []

    def episode(self, ret, success):
        self.returns.append(ret)
        self.successes.append(success)

    def point(self, steps):
        if not self.returns:
            return None
        r = float(np.mean(self.returns[-self.window:]))
        s = float(np.mean(self.successes[-self.window:]))
        self.rows.append((steps, r, s, len(self.returns)))
        return r, s

    def write(self, out_dir, title):
        with open(os.path.join(out_dir, "ppo_reach_curve.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["env_steps", "mean_return", "success_rate", "episodes"])
            w.writerows(self.rows)
        if not self.rows:
            return
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        steps = np.array([r[0] for r in self.rows])
        fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        a.plot(steps, [r[1] for r in self.rows], color="tab:blue")
        a.set_ylabel("episodic return\n(mean of last %d)" % self.window)
        a.grid(alpha=0.3)
        b.plot(steps, [r[2] for r in self.rows], color="tab:green")
        b.axhline(0.9, color="gray", ls="--", lw=1)
        b.set_ylim(-0.02, 1.02)
        b.set_ylabel("success rate\n(last %d, sampled actions)" % self.window)
        b.set_xlabel("env steps")
        b.grid(alpha=0.3)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "ppo_reach_curve.png"), dpi=110)
        plt.close(fig)


def save_checkpoint(path, net, obs_norm, lay, args, targets, steps):
    """(...) => `path` written atomically: an .npz of arrays (model/NAME: the state dict,
    obs_rms/mean and /var, ARRAY_KEYS) plus meta.json (a uint8 array) with everything else."""
    meta = {"version": CHECKPOINT_VERSION, "obs_dim": lay.obs_dim,
            "action_dim": lay.action_dim, "policy_dim": policy_dim(lay, args.policy),
            "hidden": args.hidden,
            "joint_names": list(lay.spec.joint_names), "train_seed": args.seed,
            "train_envs": getattr(args, "train_envs", None), "policy": args.policy,
            "delta_scale": args.delta_scale, "features": args.features, "env_steps": steps,
            "obs_rms_count": float(obs_norm.rms.count),
            # how it was trained (for the record; evaluation needs none of it)
            "train_settings": {k: getattr(args, k) for k in TRAIN_SETTINGS}}
    arrays = {"model/" + k: v.detach().cpu().numpy() for k, v in net.state_dict().items()}
    arrays["obs_rms/mean"] = np.asarray(obs_norm.rms.mean, dtype=np.float64)
    arrays["obs_rms/var"] = np.asarray(obs_norm.rms.var, dtype=np.float64)
    arrays["action_low"] = np.asarray(lay.low, dtype=np.float64)
    arrays["action_high"] = np.asarray(lay.high, dtype=np.float64)
    arrays["train_targets"] = np.asarray(targets, dtype=np.float64).reshape(-1, 3)
    arrays["meta.json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path + ".tmp", "wb") as f:
        np.savez(f, **arrays)
    os.replace(path + ".tmp", path)


def train(args):
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    env, lay = make_env(args, args.envs)
    args.train_envs = env.num_envs
    n, t_len = env.num_envs, args.num_steps
    obs_dim = feature_dim(lay.obs_dim, lay.action_dim, args.features)
    act_dim = policy_dim(lay, args.policy)
    net = ActorCritic(obs_dim, act_dim, args.hidden, args.log_std_init, args.log_std_min)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, eps=1e-5)
    obs_norm = ObsNormalizer(obs_dim)
    rew_scale = RewardScaler(n, args.gamma)
    curve = Curve(args.window)
    os.makedirs(args.out, exist_ok=True)
    ckpt = os.path.join(args.out, "ppo_reach.npz")
    batch = n * t_len
    updates = max(1, args.total_steps // batch)
    mb_size = max(1, batch // args.minibatches)
    print("ppo_reach: %s" % ("gymnasium %s VectorEnv" % sys.modules["gymnasium"].__version__
                             if HAVE_GYMNASIUM else "no gymnasium: the client's own VectorEnv API"))
    print("ppo_reach: server %s, %d envs x %d steps = %d per update, %d updates (%d env steps), "
          "obs %d, actions %d (policy %s, %d)" % (lay.spec.server_name, n, t_len, batch, updates,
                                                  updates * batch, lay.obs_dim, lay.action_dim,
                                                  args.policy, act_dim), flush=True)

    raw, _ = env.reset(seed=args.seed)
    x = obs_norm(features(lay, raw, args.features), update=True)
    base = hold_action(lay, raw, args.policy)
    prev_done = np.zeros(n, dtype=bool)  # the next step is a reset step (NEXT_STEP)
    ep_ret = np.zeros(n)
    targets = list(lay.field(raw, "target").copy())
    steps = 0
    start = time.monotonic()
    env_time = 0.0
    buf_x = np.zeros((t_len, n, obs_dim), dtype=np.float32)
    buf_a = np.zeros((t_len, n, act_dim), dtype=np.float32)
    buf_base = np.zeros((t_len, n, act_dim), dtype=np.float32)
    buf_logp = np.zeros((t_len, n), dtype=np.float32)
    buf_r = np.zeros((t_len, n))
    buf_v = np.zeros((t_len, n))
    buf_nv = np.zeros((t_len, n))
    buf_term = np.zeros((t_len, n))
    buf_done = np.zeros((t_len, n))
    buf_valid = np.zeros((t_len, n), dtype=bool)
    for update in range(updates):
        frac = 1.0 - update / updates
        for g in opt.param_groups:
            g["lr"] = args.lr * frac
        for t in range(t_len):
            with torch.no_grad():
                xt = torch.as_tensor(x, dtype=torch.float32)
                d = net.dist(xt, torch.as_tensor(base))
                a = d.sample()
                buf_logp[t] = d.log_prob(a).sum(-1).numpy()
                buf_v[t] = net.value(xt).numpy()
            buf_x[t] = x
            buf_base[t] = base
            buf_a[t] = a.numpy()
            buf_valid[t] = ~prev_done
            t0 = time.monotonic()
            sent = env_action(lay, raw, a.numpy(), args.policy, args.delta_scale)
            raw, reward, term, trunc, info = env.step(sent)
            env_time += time.monotonic() - t0
            steps += n
            done = term | trunc
            valid = ~prev_done
            # episode bookkeeping on real steps; a reset step starts the next episode
            ep_ret[valid] += reward[valid]
            for i in np.nonzero(valid & done)[0]:
                curve.episode(ep_ret[i], bool(term[i]))
                ep_ret[i] = 0.0
            for i in np.nonzero(prev_done)[0]:
                targets.append(lay.field(raw[i], "target").copy())
            # the learner's reward is the env's own: the task serves the shaping (progress
            # term, success reward); a reset step's reward is nothing
            shaped = np.where(valid, np.asarray(reward, dtype=np.float64), 0.0)
            buf_r[t] = np.where(valid, rew_scale(shaped, done & valid), 0)
            buf_term[t] = term & valid
            buf_done[t] = done & valid
            x = obs_norm(features(lay, raw, args.features), update=True)
            base = hold_action(lay, raw, args.policy)
            prev_done = done & valid
        # V(obs after step t) is the value the next step computed (under NEXT_STEP the
        # observation after a last step is the episode's final one, the reset step's input)
        buf_nv[:-1] = buf_v[1:]
        with torch.no_grad():
            buf_nv[-1] = net.value(torch.as_tensor(x, dtype=torch.float32)).numpy()
        adv = gae(buf_r, buf_v, buf_nv, buf_term, buf_done, args.gamma, args.lam)
        ret = adv + buf_v
        mask = buf_valid.reshape(-1)
        bx = torch.as_tensor(buf_x.reshape(-1, obs_dim)[mask])
        ba = torch.as_tensor(buf_a.reshape(-1, act_dim)[mask])
        bbase = torch.as_tensor(buf_base.reshape(-1, act_dim)[mask])
        blogp = torch.as_tensor(buf_logp.reshape(-1)[mask])
        badv = torch.as_tensor(adv.reshape(-1)[mask], dtype=torch.float32)
        bret = torch.as_tensor(ret.reshape(-1)[mask], dtype=torch.float32)
        m = bx.shape[0]
        stats = []
        for _ in range(args.epochs):
            perm = torch.randperm(m)
            for s0 in range(0, m, mb_size):
                idx = perm[s0:s0 + mb_size]
                d = net.dist(bx[idx], bbase[idx])
                logp = d.log_prob(ba[idx]).sum(-1)
                ratio = (logp - blogp[idx]).exp()
                a_mb = badv[idx]
                a_mb = (a_mb - a_mb.mean()) / (a_mb.std() + 1e-8) if len(idx) > 1 else a_mb
                pg = torch.max(-a_mb * ratio,
                               -a_mb * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
                v_loss = 0.5 * ((net.value(bx[idx]) - bret[idx]) ** 2).mean()
                entropy = d.entropy().sum(-1).mean()
                loss = pg + args.vf_coef * v_loss - args.ent_coef * entropy
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(net.parameters(), args.max_grad_norm)
                opt.step()
                stats.append((loss.item(), pg.item(), v_loss.item(), entropy.item()))
        loss_mean = np.mean(stats, axis=0)
        if not np.all(np.isfinite(loss_mean)):
            raise SystemExit("ppo_reach: loss is not finite at update %d: %s" % (update,
                                                                                  loss_mean))
        point = curve.point(steps)
        wall = time.monotonic() - start
        if update % args.log_every == 0 or update == updates - 1:
            r, s = point if point else (float("nan"), float("nan"))
            print("update %4d  steps %8d  episodes %6d  return %9.2f  success %.3f  loss %.4f "
                  "(pg %.4f v %.4f ent %.3f)  std %.3f  %5.0f env steps/s  env %.0f%%  wall %.0fs"
                  % (update, steps, len(curve.returns), r, s, loss_mean[0], loss_mean[1],
                     loss_mean[2], loss_mean[3], net.log_std.exp().mean().item(),
                     steps / wall, 100 * env_time / wall, wall), flush=True)
        if update % args.save_every == 0 or update == updates - 1:
            save_checkpoint(ckpt, net, obs_norm, lay, args, targets, steps)
            curve.write(args.out, "PPO on armenv reach (%s), %d envs" % (lay.spec.server_name,
                                                                          n))
    wall = time.monotonic() - start
    env.close()
    print("ppo_reach: trained %d env steps in %.1f s wall (%.0f env steps/s, %.0f%% of it "
          "waiting for the server), %d episodes, last success rate %.3f; checkpoint %s, "
          "curve %s" % (steps, wall, steps / wall, 100 * env_time / wall, len(curve.returns),
                        curve.rows[-1][2] if curve.rows else float("nan"), ckpt,
                        os.path.join(args.out, "ppo_reach_curve.png")), flush=True)
    return ckpt


# ---------------------------------------------------------------------------------------------
# evaluation

def read_checkpoint(path, what="ppo_reach"):
    """(path) => the checkpoint as a dict: meta.json's entries, "model" (the state dict as
    tensors), "obs_rms" (mean, var, count) and ARRAY_KEYS as numpy arrays. Nothing but arrays of
    numbers and one JSON text is read (np.load with allow_pickle=False): a pickle, such as one
    whose __reduce__ calls exec, or a torch.save file is refused with one line, and never run."""
    def fail(why):
        raise SystemExit("%s: checkpoint %s: %s" % (what, path, why))
    if not os.path.isfile(path):
        fail("no such file" if not os.path.exists(path) else "not a regular file")
    if not zipfile.is_zipfile(path):
        fail("cannot be read: not a version-%d checkpoint (an .npz archive); a pickle or "
             "torch.save file is refused, since loading one can run code: retrain it"
             % CHECKPOINT_VERSION)
    try:
        with zipfile.ZipFile(path) as z:
            total = sum(i.file_size for i in z.infolist())
        if total > CHECKPOINT_MAX_BYTES:
            fail("unpacks to %d bytes, more than the limit of %d" % (total, CHECKPOINT_MAX_BYTES))
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(bytes(arrays.pop("meta.json")).decode())
    except SystemExit:
        raise
    except KeyError:
        fail("not a ppo_reach checkpoint (no meta.json)")
    except Exception as e:  # a truncated or foreign archive, an object array, bad JSON
        text = str(e).strip().splitlines()
        fail("cannot be read: %s" % (text[-1] if text else type(e).__name__))
    if not isinstance(meta, dict) or meta.get("version") not in READABLE_VERSIONS:
        fail("not a ppo_reach checkpoint of version %s"
             % " or ".join(str(v) for v in READABLE_VERSIONS))
    c = dict(meta)
    try:
        c["model"] = {k[len("model/"):]: torch.from_numpy(v.copy())
                      for k, v in arrays.items() if k.startswith("model/")}
        c["obs_rms"] = {"mean": arrays["obs_rms/mean"], "var": arrays["obs_rms/var"],
                        "count": meta["obs_rms_count"]}
        for k in ARRAY_KEYS:
            c[k] = arrays[k]
    except (KeyError, TypeError) as e:
        fail("not a ppo_reach checkpoint (missing %s)" % e)
    return c


def load_policy(path):
    """(checkpoint path) => (actor-critic, observation normaliser, the checkpoint's dict); a
    checkpoint of a removed or unknown policy is refused with one line."""
    c = read_checkpoint(path)
    policy = c.get("policy")
    if policy in REMOVED_POLICIES:
        raise SystemExit("ppo_reach: checkpoint %s: --policy %s (tool moves turned into joint "
                         "targets by this side's own kinematics) was removed: retrain with "
                         "--policy env-%s, the env's %s mode" % (
                             path, policy, policy, ENV_MODES["env-" + policy]))
    if policy not in POLICIES:
        raise SystemExit("ppo_reach: checkpoint %s: unknown policy %r (this version knows %s)"
                         % (path, policy, ", ".join(POLICIES)))
    try:
        dim = feature_dim(c["obs_dim"], c["action_dim"], c["features"])
        net = ActorCritic(dim, c.get("policy_dim", c["action_dim"]), c["hidden"], 0.0)
        net.load_state_dict(c["model"])
        norm = ObsNormalizer(dim)
        norm.rms.load(c["obs_rms"])
        if norm.rms.mean.shape != (dim,) or norm.rms.var.shape != (dim,):
            raise ValueError("observation statistics of shape %s, expected (%d,)"
                             % (norm.rms.mean.shape, dim))
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        text = str(e).strip().splitlines()
        raise SystemExit("ppo_reach: checkpoint %s: inconsistent: %s"
                         % (path, text[0] if text else type(e).__name__))
    return net, norm, c


class _HandshakeLayout:
    """The Layout of an `armenv rollout` policy process: the same fields and position bounds,
    read from its handshake (scripts/armenv_client/policy_host.py) instead of a server's spec."""

    def __init__(self, hello):
        self.fields = {f["name"]: (f["offset"], f["size"]) for f in hello["observation_fields"]}
        self.low = np.asarray(hello["position_low"], dtype=np.float64)
        self.high = np.asarray(hello["position_high"], dtype=np.float64)
        self.action_dim = int(hello["action_size"])
        self.obs_dim = int(hello["observation_size"])

    def field(self, obs, name):
        offset, size = self.fields[name]
        return obs[..., offset:offset + size]


def rollout_policy(hello):
    """`armenv rollout --policy ppo:CKPT`: (policy-process handshake, arg = the checkpoint) =>
    the checkpoint's deterministic actor as a policy(obs, episodes, steps): for the env-mode
    policies the actor's clipped output in the env's Cartesian mode (n, 3), for the others
    position-mode joint targets (n, nu) in rad or m. Run the rollout with the env config and
    gains the learner trained on (scripts/agents/ppo_reach_env_modes.yaml,
    ppo_reach_controllers.yaml)."""
    net, obs_norm, c = load_policy(hello["arg"])
    lay = _HandshakeLayout(hello)
    if lay.obs_dim != c["obs_dim"] or lay.action_dim != c["action_dim"]:
        raise SystemExit("ppo_reach: the rollout's arm (obs %d, actions %d) is not the "
                         "checkpoint's (obs %d, actions %d)" % (lay.obs_dim, lay.action_dim,
                                                                c["obs_dim"], c["action_dim"]))
    if not (np.allclose(lay.low, c["action_low"]) and np.allclose(lay.high, c["action_high"])):
        raise SystemExit("ppo_reach: the rollout's joint ranges are not the checkpoint's")
    if "target" not in lay.fields or lay.fields["target"][1] != 3:
        raise SystemExit("ppo_reach: the rollout's task is %r, not reach (--task reach)"
                         % hello.get("task"))

    def policy(obs, episodes, steps):
        obs = np.asarray(obs, dtype=np.float64)
        x = obs_norm(features(lay, obs, c["features"]), update=False)
        base = hold_action(lay, obs, c["policy"])
        with torch.no_grad():
            a = (torch.as_tensor(base) + net.actor(torch.as_tensor(x, dtype=torch.float32)))
        n = np.clip(env_action(lay, obs, a.numpy(), c["policy"], c["delta_scale"]), -1.0, 1.0)
        if c["policy"] in ENV_MODES:
            return n.astype(np.float64)  # the env's mode takes the actor's output itself
        # the normalised target back to the joint range: -1 -> low, 1 -> high
        return lay.low + (n.astype(np.float64) + 1.0) * 0.5 * (lay.high - lay.low)

    policy.action_mode = ENV_MODES.get(c["policy"], "position")
    if policy.action_mode not in hello.get("modes", {"position": 0}):
        raise SystemExit("ppo_reach: the rollout's arm has no %s mode (a checkpoint of --policy "
                         "%s needs it)" % (policy.action_mode, c["policy"]))
    policy.name = "ppo_reach %s" % os.path.basename(hello["arg"])
    return policy


def evaluate(args):
    torch.set_num_threads(args.torch_threads)
    net, obs_norm, c = load_policy(args.eval)
    if args.seed == c["train_seed"]:
        raise SystemExit("ppo_reach: --seed %d is the training seed: pick another so the "
                         "targets are new" % args.seed)
    args.policy = c["policy"]  # the env's mode is the checkpoint's (env-mode policies)
    env, lay = make_env(args, args.envs)
    if env.num_envs > args.episodes:  # no env without an episode to run
        env.close()
        env, lay = make_env(args, args.episodes)
    if lay.obs_dim != c["obs_dim"] or list(lay.spec.joint_names) != list(c["joint_names"]):
        raise SystemExit("ppo_reach: the server's arm (joints %s, obs %d) is not the "
                         "checkpoint's (joints %s, obs %d)" % (lay.spec.joint_names, lay.obs_dim,
                                                              c["joint_names"], c["obs_dim"]))
    n = env.num_envs
    # env k of a vector env seeded s runs seed s + k (DeriveEnvSeed), so nearby seeds share
    # streams: the evaluation's seeds must all differ from the training envs' seeds
    t, tn = c["train_seed"], c.get("train_envs") or 1
    if args.seed < t + tn and t < args.seed + n:
        env.close()
        raise SystemExit("ppo_reach: --seed %d gives envs the seeds %d..%d, which overlap the "
                         "training seeds %d..%d (env k of seed s runs seed s + k): pick a seed "
                         "at least %d away from the training seed so the targets are new"
                         % (args.seed, args.seed, args.seed + n - 1, t, t + tn - 1, tn))
    # env i runs a fixed number of episodes, decided before any result: taking the first N
    # episodes to finish would favour the short (successful) ones
    quota = np.array([args.episodes // n + (1 if i < args.episodes % n else 0)
                      for i in range(n)])
    torch.manual_seed(args.seed)  # --sample: the evaluation's draws follow its seed
    done_eps = np.zeros(n, dtype=int)
    successes, finals, targets = 0, [], []
    raw, _ = env.reset(seed=args.seed)
    targets.extend(lay.field(raw, "target"))
    prev_done = np.zeros(n, dtype=bool)
    while np.any(done_eps < quota):
        x = obs_norm(features(lay, raw, c["features"]), update=False)
        base = hold_action(lay, raw, c["policy"])
        with torch.no_grad():
            xt = torch.as_tensor(x, dtype=torch.float32)
            if args.sample:
                a = net.dist(xt, torch.as_tensor(base)).sample()
            else:
                a = torch.as_tensor(base) + net.actor(xt)
            a = env_action(lay, raw, a.numpy(), c["policy"], c["delta_scale"])
        raw, reward, term, trunc, info = env.step(a)
        valid = ~prev_done
        done = term | trunc
        for i in np.nonzero(valid & done)[0]:
            if done_eps[i] < quota[i]:
                done_eps[i] += 1
                successes += bool(term[i])
                finals.append(float(np.linalg.norm(lay.field(raw[i], "target") -
                                                   lay.field(raw[i], "ee_pos"))))
        for i in np.nonzero(prev_done)[0]:
            if done_eps[i] < quota[i]:
                targets.append(lay.field(raw[i], "target"))
        prev_done = done & valid
    env.close()
    total = int(quota.sum())
    train_targets = np.asarray(c["train_targets"]).reshape(-1, 3)
    targets = np.asarray(targets[:total])
    if len(train_targets):
        near = np.array([np.min(np.linalg.norm(train_targets - p, axis=1)) for p in targets])
        print("ppo_reach: %d evaluation targets; %d equal a training target; nearest training "
              "target at median %.3f m (of %d trained on)" % (len(targets),
                                                              int(np.sum(near < 1e-9)),
                                                              float(np.median(near)),
                                                              len(train_targets)))
    print("ppo_reach: final distance median %.4f m, max %.4f m (threshold of the task: success "
          "ends the episode)" % (float(np.median(finals)), float(np.max(finals))))
    rate = successes / total
    print("%ssuccess rate %.3f over %d episodes" % ("sampled policy: " if args.sample else "",
                                                    rate, total), flush=True)
    return rate


def main():
    p = add_backend_arguments(_common.parser(__doc__))
    p.add_argument("--eval", metavar="CHECKPOINT", default=None,
                   help="evaluate this checkpoint instead of training")
    p.add_argument("--episodes", type=int, default=100, help="--eval: episodes")
    p.add_argument("--sample", action="store_true",
                   help="--eval: sample the policy's Gaussian (its training-time log-std floor "
                   "included) instead of acting with its mean")
    p.add_argument("--out", default="ppo_reach_out", help="folder for checkpoint and curve")
    p.add_argument("--total-steps", type=int, default=1_000_000, help="env steps to train")
    p.add_argument("--num-steps", type=int, default=64, help="steps per env per update")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--minibatches", type=int, default=8)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--lam", type=float, default=0.95)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--policy", default="env-cylindrical", metavar="|".join(POLICIES),
                   help="env-cylindrical (default) = the env's ee_delta_cyl mode (3 values: a "
                   "tool move of ee_step m of radius, ee_rot_step rad of turn about the base's "
                   "axis and ee_step m of height per unit; the env's IK does the rest; serve "
                   "with ppo_reach_env_modes.yaml); env-cartesian = the env's ee_delta_pos "
                   "(x, y, z); the joint-space ones, in normalized_position: delta = joint "
                   "targets q + DELTA_SCALE * clip(a, -1, 1) rad; residual = the mean is the "
                   "normalised action holding the current joint positions + the network's "
                   "output; absolute = the mean is the normalised target itself")
    p.add_argument("--delta-scale", type=float, default=None,
                   help="--policy delta: rad of joint target offset per unit action (default "
                   "%.2f); the env's modes scale by the config's cartesian.ee_step"
                   % DEFAULT_DELTA_SCALE)
    p.add_argument("--features", choices=FEATURES, default="obs+delta+sincos+cyl",
                   help="the policy's input")
    p.add_argument("--log-std-min", type=float, default=None,
                   help="a floor on the log standard deviation while training, so it keeps "
                   "exploring (default -1.2 for the tool-move policies: without it the std fell "
                   "to 0.07 and success stalled near 0.8; none for the joint policies); "
                   "evaluation runs the mean either way")
    p.add_argument("--log-std-init", type=float, default=None,
                   help="initial log standard deviation of the Gaussian policy (default 0 for "
                   "the tool-move policies, whose actions must reach +-1; -2 for the joint "
                   "policies, where 0.14 rad of noise already moves the tool by decimetres)")
    p.add_argument("--window", type=int, default=100, help="episodes per curve point")
    p.add_argument("--log-every", type=int, default=5, help="updates between log lines")
    p.add_argument("--save-every", type=int, default=20, help="updates between checkpoints")
    p.add_argument("--torch-threads", type=int, default=1)
    args = check_backend_arguments(p, p.parse_args())
    for name in ("episodes", "total_steps", "num_steps", "epochs", "minibatches", "hidden",
                 "window", "log_every", "save_every", "torch_threads"):
        if getattr(args, name) < 1:
            p.error("--%s must be >= 1" % name.replace("_", "-"))
    if args.envs is not None and args.envs < 1:
        p.error("--envs must be >= 1")
    if args.policy in REMOVED_POLICIES:
        raise SystemExit("ppo_reach: --policy %s (tool moves turned into joint targets by this "
                         "side's own kinematics) was removed: use --policy env-%s, the env's %s "
                         "mode" % (args.policy, args.policy, ENV_MODES["env-" + args.policy]))
    if args.policy not in POLICIES:
        p.error("--policy %s: not one of %s" % (args.policy, ", ".join(POLICIES)))
    if args.delta_scale is not None and args.policy != "delta":
        p.error("--delta-scale is --policy delta's; the env's modes scale by cartesian.ee_step "
                "in the server's config")
    if args.log_std_min is None and args.policy in TOOL_MOVES:
        args.log_std_min = -1.2
    if args.log_std_init is None:
        args.log_std_init = 0.0 if args.policy in TOOL_MOVES else -2.0
    if args.delta_scale is None:
        args.delta_scale = DEFAULT_DELTA_SCALE if args.policy == "delta" else 1.0
    if not args.delta_scale > 0:
        p.error("--delta-scale must be > 0")
    if args.eval:
        evaluate(args)
    else:
        train(args)


if __name__ == "__main__":
    main()
