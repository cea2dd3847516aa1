"""The round trip of `armenv sysid fit` through `armenv serve` (issue 27): a paper arm with its
link densities, damping, friction and armature perturbed (the truth) is excited and recorded,
`sysid fit` fits the unperturbed spec (the prior) to it, and the fitted spec goes through
`armenv model urdf` and `urdf2mjcf` into `armenv serve`; the held-out recording's actions, played
through the Python client over LCM, give the held-out qpos RMS the fit's own replay reported.
The session's LCM log (joint states, step requests, replies) is then read by `sysid fit --data
LOG`: every row it reads has its step's command.

Runs inside the private network namespace of scripts/tests.d/40-net.sh (LCM_DEFAULT_URL udpm
with ttl=0); skips elsewhere. Needs python3-h5py.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from armenv_client import ArmEnv, Client, Lcm  # noqa: E402

h5py = pytest.importorskip("h5py", reason="python3-h5py not installed")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
BIN = os.path.join(BUILD, "bin")
MODELS = os.path.join(ROOT, "mjcf", "models")
CONTROLLERS = os.path.join(MODELS, "paper_arm5_controllers.yaml")
SERVER = "sysid%d" % os.getpid()
HELD_STEPS = 3000  # 3 s at 1 kHz
# the served replay against the fit's own (same MJCF, same actions, same physics): rad
SAME_RMS = 1e-9
# joint states a second: several between two steps, so every step's state is in the log
PUBLISH_RATE = 5000
# s between two steps' requests at least: the server waits for messages in whole milliseconds
# between its joint states, so a step every 3 ms has its state published at least once
STEP_PACE = 0.003


def run(*args):
    p = subprocess.run(list(args), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, (args, p.stderr)
    return p.stdout


def perturbed_specs(out):
    """The prior (the paper arm with Coulomb friction and armature) and the truth (its
    densities, damping, friction and armature moved by up to +-50 %), as sysid_recovery.sh"""
    text = open(os.path.join(MODELS, "paper_arm5.yaml")).read()
    shipped = "dynamics: {damping: 1.0, friction: 0}"
    assert text.count(shipped) == 5
    prior, truth = text, text
    for k, (f, a, d, fs, as_) in enumerate(zip([20, 20, 10, 5, 1], [2, 2, 1, 0.5, 0.1],
                                               [1.5, 0.6, 1.3, 0.5, 1.2],
                                               [0.7, 1.4, 0.5, 1.3, 0.8],
                                               [1.3, 0.5, 1.5, 0.7, 1.4])):
        prior = prior.replace(shipped, "dynamics: {damping: 1.0, friction: %g, armature: %g}"
                              % (f, a), 1)
        truth = truth.replace(shipped, "dynamics: {damping: %g, friction: %g, armature: %g}"
                              % (d, f * fs, a * as_), 1)
    for density in [1.0, 1.4, 0.6, 1.3, 0.7, 1.5]:
        truth = truth.replace("density: 1024\n", "density: %g\n" % (1024 * density), 1)
    paths = {}
    for name, t in (("prior", prior), ("truth", truth)):
        paths[name] = os.path.join(out, name + ".yaml")
        open(paths[name], "w").write(t)
    return paths


def mjcf_of(spec, out):
    urdf, xml = out + ".urdf", out + ".xml"
    run(os.path.join(BIN, "armenv"), "model", "urdf", spec, "-o", urdf)
    run(os.path.join(BIN, "urdf2mjcf"), urdf, "--controllers", CONTROLLERS, "--prune-collisions",
        "--contact-pairs", "--quiet", "-o", xml)
    return xml


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    out = str(tmp_path_factory.mktemp("sysid"))
    specs = perturbed_specs(out)
    truth = mjcf_of(specs["truth"], os.path.join(out, "truth"))
    khz = os.path.join(out, "khz.yaml")
    open(khz, "w").write("timestep: 0.001\ncontrol_period: 0.001\ngravity_compensation: true\n")
    armenv = os.path.join(BIN, "armenv")
    data, held = os.path.join(out, "data.h5"), os.path.join(out, "held.h5")
    for seed, path, seconds in ((1, data, 10), (2, held, HELD_STEPS / 1000)):
        run(armenv, "sysid", "excite", "--model", truth, "--config", khz, "--spec",
            specs["prior"], "--duration", str(seconds), "--period", str(min(seconds, 10)),
            "--candidates", "20", "--refine", "0", "--seed", str(seed), "-o", path)
    fitted_spec, report = os.path.join(out, "fitted.yaml"), os.path.join(out, "report.json")
    run(armenv, "sysid", "fit", "--data", data, "--spec", specs["prior"], "-o", fitted_spec,
        "--heldout", held, "--controllers", CONTROLLERS, "--report", report)
    return {"out": out, "khz": khz, "held": held, "prior": specs["prior"],
            "mjcf": mjcf_of(fitted_spec, os.path.join(out, "fitted")),
            "report": json.load(open(report))}


def test_served_fitted_spec_replays_the_heldout_data_as_the_fit_did(fitted):
    out = fitted["out"]
    log = os.path.join(out, "session.lcmlog")
    logger = None
    if shutil.which("lcm-logger"):
        logger = subprocess.Popen(["lcm-logger", "--quiet", "--flush-interval=50", log],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    proc = subprocess.Popen([os.path.join(BIN, "armenv"), "serve", "--model", fitted["mjcf"],
                             "--controllers", CONTROLLERS, "--config", fitted["khz"],
                             "--envs", "1", "--task", "none", "--max-episode-steps",
                             str(HELD_STEPS), "--name", SERVER, "--publish-rate", str(PUBLISH_RATE)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lcm = Lcm()
        Client(lcm, SERVER, timeout_ms=200, attempts=50).spec()  # waits until it answers
        # the logger records before the first request (bounded: its file fills from the
        # server's stream within a flush interval once it listens)
        for _ in range(200):
            if logger is None or (os.path.exists(log) and os.path.getsize(log) > 0):
                break
            time.sleep(0.05)
        env = ArmEnv(SERVER, lcm=lcm, mode="position")
        spec = env.server_spec
        with h5py.File(fitted["held"], "r") as f:
            actions = f["episode_000000/actions"][:]
            recorded_obs = f["episode_000000/observations"][:]
        assert actions.shape == (HELD_STEPS, 5)
        obs, _ = env.reset()
        served = [spec.field(obs, "qpos")]
        for a in actions:
            began = time.monotonic()
            obs, _, _, _, _ = env.step(a)
            served.append(spec.field(obs, "qpos"))
            while logger is not None and time.monotonic() - began < STEP_PACE:
                pass
        env.close()
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
        if logger is not None:
            logger.terminate()
            logger.wait(timeout=30)
    assert proc.returncode == 0, err
    recorded = np.array([spec.field(o, "qpos") for o in recorded_obs])
    rms = np.sqrt(((np.array(served) - recorded) ** 2).mean(axis=0))
    fit_rms = np.array(fitted["report"]["heldout"]["rms_after"])
    prior_rms = np.array(fitted["report"]["heldout"]["rms_before"])
    print("served replay qpos RMS per joint, rad:", rms, "the fit's own:", fit_rms,
          "the prior's:", prior_rms)
    assert np.all(np.abs(rms - fit_rms) <= SAME_RMS), (rms, fit_rms)
    assert np.linalg.norm(prior_rms) > 10 * np.linalg.norm(rms)

    # the session's log: the fitted spec's own motion over LCM, with its commands
    if logger is None:
        pytest.skip("lcm-logger not installed: the log half is not run")
    p = subprocess.run([os.path.join(BIN, "armenv"), "sysid", "fit", "--data", log,
                        "--server", SERVER, "--spec", fitted["prior"],
                        "-o", os.path.join(out, "from_log.yaml")],
                       capture_output=True, text=True, timeout=600)
    print(p.stdout[:600], p.stderr[:600])
    # every row read has its step's command (the stream samples the server on a wall clock:
    # a loaded machine may skip a step's state, which the fit then refuses as a gap)
    samples = re.search(r"env 0 episode 0 of 1: (\d+) samples", p.stdout)
    assert samples, p.stdout + p.stderr
    n = int(samples.group(1))
    assert n > HELD_STEPS // 2, p.stdout
    assert "commands: %d steps' position actions" % (n - 1) in p.stdout, p.stdout + p.stderr
    if n == HELD_STEPS + 1:
        assert p.returncode == 0 or "too little excitation" in p.stderr, p.stderr
    else:
        assert p.returncode == 1 and "(a gap in the data)" in p.stderr, p.stderr
    assert p.stderr.count("\n") <= 1, p.stderr
    if p.returncode == 0:
        assert "actuator lag: not fitted: the commands are position actions" in p.stdout
