#!/usr/bin/python3
"""A standard PPO, for any Gymnasium vector env: the clipped-surrogate algorithm of Schulman et
al. 2017 ("Proximal Policy Optimization Algorithms", arXiv:1707.06347) with its published
MuJoCo settings, in the form CleanRL's ppo_continuous_action popularised (Huang et al. 2022,
"The 37 Implementation Details of PPO"), written here from those descriptions. Nothing in it
knows armenv: the env comes from `gymnasium.make_vec(ENV_ID, ...)` and only Gymnasium's own
vector wrappers sit between the two (RecordEpisodeStatistics, ClipAction,
NormalizeObservation, TransformObservation (clip +-10), NormalizeReward, TransformReward
(clip +-10)). It is the test of armenv's claim that other people's learners solve its tasks.

Settings (the published ones): Adam lr 3e-4 annealed linearly to 0, eps 1e-5; a batch of 2048
transitions per update (8 envs x 256 steps), 10 epochs of 32 minibatches of 64; gamma 0.99,
GAE lambda 0.95; clip 0.2 on the ratio and the value; entropy coefficient 0, value coefficient
0.5, gradient norm 0.5; per-minibatch advantage normalisation; two tanh layers of 64 for the
actor and the critic, orthogonal initialisation (sqrt 2, actor head 0.01, critic head 1), a
state-independent log std starting at 0.

Autoreset is Gymnasium 1.x's NEXT_STEP: the step after an episode's end is a reset step whose
action is ignored; those transitions are masked out of the loss (Gymnasium's documented
convention for vector envs).

Success, for --eval: the fraction of episodes that end terminated (not truncated) -- the
goal-reached end of a task that terminates on success, such as armenv's reach. --eval runs the
policy as trained, sampling its Gaussian (seeded by --seed), as CleanRL's own evaluator of
ppo_continuous_action does; --deterministic acts with the Gaussian's mean instead.

    armenv serve --model mjcf/models/paper_arm5.xml --task reach --envs 8 --name reach &
    ppo_standard.py --server reach --mode ee_delta_pos --seed 1 --out build/ppo_std
    ppo_standard.py --server reach --mode ee_delta_pos --eval build/ppo_std/ppo_standard.pt \\
        --episodes 100 --seed 1001
"""
import argparse
import csv
import json
import os
import sys
import time

import numpy as np

try:
    import torch
    from torch import nn
except ImportError:
    sys.exit("ppo_standard: python3-torch missing: apt-get install python3-torch "
             "(run with /usr/bin/python3)")

if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
try:
    import gymnasium as gym
    from gymnasium.wrappers import vector as vw
except ImportError:
    sys.exit("ppo_standard: needs Gymnasium >= 1.0 (set ARMENV_GYMNASIUM_PATH to where it is)")

# the env's package registers its ids (armenv/Reach-v0, ...) on import
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import armenv_client  # noqa: E402,F401
from armenv_client.cli import add_backend_arguments, check_backend_arguments, env_kwargs  # noqa


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default="armenv/Reach-v0")
    p.add_argument("--server", default=None, help="the env's server (make_vec keyword; or "
                   "--backend local --model MJCF)")
    p.add_argument("--mode", default="ee_delta_pos", help="the env's action mode (keyword)")
    p.add_argument("--url", default=None)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--total-timesteps", type=int, default=1_000_000)
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--num-steps", type=int, default=256, help="steps per env per update")
    p.add_argument("--anneal-lr", type=int, default=1)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=32)
    p.add_argument("--update-epochs", type=int, default=10)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--out", default="ppo_standard_out")
    p.add_argument("--eval", default=None, help="a checkpoint to evaluate instead of training")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--deterministic", action="store_true",
                   help="--eval: act with the Gaussian's mean instead of sampling it")
    p.add_argument("--log-every", type=int, default=10)
    add_backend_arguments(p, server_required=True)
    return check_backend_arguments(p, p.parse_args())


def layer(n_in, n_out, std=np.sqrt(2), bias=0.0):
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, bias)
    return lin


class Agent(nn.Module):
    def __init__(self, obs_dim, act_dim):
        super().__init__()
        self.critic = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                    layer(64, 1, 1.0))
        self.actor_mean = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                        layer(64, act_dim, 0.01))
        self.actor_logstd = nn.Parameter(torch.zeros(1, act_dim))

    def value(self, x):
        return self.critic(x)

    def act(self, x, action=None):
        mean = self.actor_mean(x)
        dist = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


def make_envs(args, num_envs, gamma, training=True):
    envs = gym.make_vec(args.env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        mode=args.mode, **env_kwargs(args))
    envs = vw.RecordEpisodeStatistics(envs)
    envs = vw.ClipAction(envs)
    envs = vw.NormalizeObservation(envs)
    envs = vw.TransformObservation(envs, lambda o: np.clip(o, -10, 10))
    if training:
        envs = vw.NormalizeReward(envs, gamma=gamma)
        envs = vw.TransformReward(envs, lambda r: np.clip(r, -10, 10))
    return envs


def obs_rms_of(envs):
    """The NormalizeObservation wrapper's running statistics (kept in the checkpoint)."""
    e = envs
    while not isinstance(e, vw.NormalizeObservation):
        e = e.env
    return e


def save(path, agent, envs, args, steps):
    rms = obs_rms_of(envs).obs_rms
    torch.save({"model": agent.state_dict(), "obs_mean": torch.as_tensor(rms.mean),
                "obs_var": torch.as_tensor(rms.var), "obs_count": torch.tensor(float(rms.count)),
                "steps": torch.tensor(steps)}, path + ".tmp")
    os.replace(path + ".tmp", path)


def train(args):
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    envs = make_envs(args, args.num_envs, args.gamma)
    n, t_len = args.num_envs, args.num_steps
    batch = n * t_len
    mb = batch // args.num_minibatches
    updates = args.total_timesteps // batch
    obs_dim = int(np.prod(envs.single_observation_space.shape))
    act_dim = int(np.prod(envs.single_action_space.shape))
    agent = Agent(obs_dim, act_dim)
    opt = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)
    os.makedirs(args.out, exist_ok=True)
    ckpt = os.path.join(args.out, "ppo_standard.pt")
    curve_path = os.path.join(args.out, "ppo_standard_curve.csv")

    obs_b = torch.zeros((t_len, n, obs_dim))
    act_b = torch.zeros((t_len, n, act_dim))
    logp_b = torch.zeros((t_len, n))
    rew_b = torch.zeros((t_len, n))
    val_b = torch.zeros((t_len, n))
    done_b = torch.zeros((t_len, n))    # this step ended its episode
    valid_b = torch.zeros((t_len, n))   # not an autoreset step (NEXT_STEP)

    obs, _ = envs.reset(seed=args.seed)
    obs = torch.as_tensor(obs, dtype=torch.float32)
    reset_next = np.zeros(n, dtype=bool)  # the next step of env i is its autoreset step
    steps, start = 0, time.monotonic()
    returns, ends = [], []  # episodic returns and whether each terminated (success)
    rows = []
    print("ppo_standard: %s via gymnasium %s, mode %s, %d envs, obs %d, actions %d, %d updates "
          "of %d" % (args.env_id, gym.__version__, args.mode, n, obs_dim, act_dim, updates, batch),
          flush=True)
    for update in range(updates):
        if args.anneal_lr:
            opt.param_groups[0]["lr"] = (1.0 - update / updates) * args.learning_rate
        for t in range(t_len):
            steps += n
            obs_b[t] = obs
            valid_b[t] = torch.as_tensor(~reset_next, dtype=torch.float32)
            with torch.no_grad():
                action, logp, _, value = agent.act(obs)
            act_b[t], logp_b[t], val_b[t] = action, logp, value.flatten()
            obs_np, reward, term, trunc, info = envs.step(action.numpy())
            done = np.logical_or(term, trunc)
            rew_b[t] = torch.as_tensor(reward, dtype=torch.float32)
            # a terminated step has no future; a truncated one is bootstrapped below
            done_b[t] = torch.as_tensor(done, dtype=torch.float32)
            if "episode" in info:
                for i in np.nonzero(info["_episode"])[0]:
                    returns.append(float(info["episode"]["r"][i]))
                    ends.append(bool(term[i]))
            # bootstrap a truncated step from the value of its final observation (NEXT_STEP:
            # the observation returned is that final one; the reset comes at the next step)
            with torch.no_grad():
                if trunc.any() and not term.all():
                    v_last = agent.value(torch.as_tensor(obs_np, dtype=torch.float32)).flatten()
                    mask = torch.as_tensor(np.logical_and(trunc, ~term))
                    rew_b[t] += args.gamma * v_last * mask
            reset_next = done
            obs = torch.as_tensor(obs_np, dtype=torch.float32)
        # GAE over the valid steps: an episode's last step does not look past its end
        with torch.no_grad():
            next_value = agent.value(obs).flatten()
            adv = torch.zeros_like(rew_b)
            last = torch.zeros(n)
            for t in reversed(range(t_len)):
                nv = next_value if t == t_len - 1 else val_b[t + 1]
                nonterminal = 1.0 - done_b[t]
                # the step after t is an autoreset step when t ended an episode: cut there
                delta = rew_b[t] + args.gamma * nv * nonterminal - val_b[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                last = last * valid_b[t]
                adv[t] = last
            ret = adv + val_b
        keep = valid_b.reshape(-1) > 0
        b_obs = obs_b.reshape(-1, obs_dim)[keep]
        b_act = act_b.reshape(-1, act_dim)[keep]
        b_logp, b_adv = logp_b.reshape(-1)[keep], adv.reshape(-1)[keep]
        b_ret, b_val = ret.reshape(-1)[keep], val_b.reshape(-1)[keep]
        m = b_obs.shape[0]
        for _ in range(args.update_epochs):
            perm = torch.randperm(m)
            for s0 in range(0, m, mb):
                idx = perm[s0:s0 + mb]
                _, logp, ent, v = agent.act(b_obs[idx], b_act[idx])
                ratio = (logp - b_logp[idx]).exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip_coef,
                                                            1 + args.clip_coef)).mean()
                v = v.flatten()
                v_clip = b_val[idx] + (v - b_val[idx]).clamp(-args.clip_coef, args.clip_coef)
                v_loss = 0.5 * torch.max((v - b_ret[idx]) ** 2, (v_clip - b_ret[idx]) ** 2).mean()
                loss = pg - args.ent_coef * ent.mean() + args.vf_coef * v_loss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
        window = ends[-100:]
        success = float(np.mean(window)) if window else float("nan")
        ret100 = float(np.mean(returns[-100:])) if returns else float("nan")
        rows.append((steps, ret100, success))
        if update % args.log_every == 0 or update == updates - 1:
            wall = time.monotonic() - start
            print("update %4d  steps %8d  episodes %6d  return %9.2f  success %.3f  loss %.4f  "
                  "std %.3f  %5.0f steps/s  wall %.0fs" % (update, steps, len(returns), ret100,
                                                           success, loss.item(),
                                                           agent.actor_logstd.exp().mean().item(),
                                                           steps / wall, wall), flush=True)
            save(ckpt, agent, envs, args, steps)
            with open(curve_path, "w", newline="") as f:
                w = csv.writer(f)
                # the columns of ppo_reach.py's curve (scripts/agents/plot_curves.py reads both)
                w.writerow(["env_steps", "mean_return", "success_rate"])
                w.writerows(rows)
    save(ckpt, agent, envs, args, steps)
    envs.close()
    print("ppo_standard: trained %d steps in %.0f s; checkpoint %s" % (
        steps, time.monotonic() - start, ckpt), flush=True)


def evaluate(args):
    c = torch.load(args.eval, map_location="cpu", weights_only=True)
    envs = make_envs(args, args.num_envs, args.gamma, training=False)
    norm = obs_rms_of(envs)
    norm.update_running_mean = False
    norm.obs_rms.mean = c["obs_mean"].numpy()
    norm.obs_rms.var = c["obs_var"].numpy()
    norm.obs_rms.count = float(c["obs_count"])
    obs_dim = int(np.prod(envs.single_observation_space.shape))
    act_dim = int(np.prod(envs.single_action_space.shape))
    agent = Agent(obs_dim, act_dim)
    agent.load_state_dict(c["model"])
    torch.manual_seed(args.seed)
    # a fixed number of episodes per env (decided before any result); the policy samples its
    # Gaussian unless --deterministic
    per_env = -(-args.episodes // args.num_envs)
    counts = np.zeros(args.num_envs, dtype=int)
    wins = np.zeros(args.num_envs, dtype=int)
    obs, _ = envs.reset(seed=args.seed)
    skip = np.zeros(args.num_envs, dtype=bool)
    while (counts < per_env).any():
        with torch.no_grad():
            x = torch.as_tensor(obs, dtype=torch.float32)
            a = (agent.actor_mean(x) if args.deterministic else agent.act(x)[0]).numpy()
        obs, _, term, trunc, _ = envs.step(a)
        for i in range(args.num_envs):
            if skip[i]:
                continue
            if (term[i] or trunc[i]) and counts[i] < per_env:
                counts[i] += 1
                wins[i] += int(term[i])
        skip = np.logical_or(term, trunc)
    envs.close()
    total = int(counts.sum())
    rate = wins.sum() / total
    print("%s policy: success rate %.3f over %d episodes" % (
        "deterministic" if args.deterministic else "sampled", rate, total), flush=True)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "ppo_standard_eval.json"), "w") as f:
        json.dump({"success_rate": rate, "episodes": total, "seed": args.seed,
                   "deterministic": bool(args.deterministic),
                   "checkpoint": args.eval}, f)


def main():
    args = parse()
    if args.eval:
        evaluate(args)
    else:
        train(args)


if __name__ == "__main__":
    main()
