"""A Gymnasium older than the client needs (CleanRL's pin, 0.29) is refused at import with one
message naming the version needed, instead of being taken for no Gymnasium (no ids registered,
silently); a new enough one is accepted (ctest gymnasium_version_py)."""
import os
import subprocess

import pytest

from conftest import GYMNASIUM_PATH, ROOT

BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))


def import_client(gymnasium_folder):
    """(folder holding a gymnasium package) => `import armenv_client` run with it first."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(gymnasium_folder),
                                                       os.path.join(ROOT, "scripts")]),
               ARMENV_BUILD_DIR=BUILD)
    return subprocess.run(["/usr/bin/python3", "-c", "import armenv_client, gymnasium; "
                           "print(sorted(k for k in gymnasium.envs.registry "
                           "if k.startswith('armenv/'))[:1])"],
                          env=env, capture_output=True, text=True)


@pytest.mark.parametrize("version", ["0.29.1", "1.0.0", "0.26.3"])
def test_a_gymnasium_too_old_is_one_clear_error(tmp_path, version):
    fake = tmp_path / "gymnasium"
    fake.mkdir()
    (fake / "__init__.py").write_text('__version__ = "%s"\n' % version)
    r = import_client(tmp_path)
    assert r.returncode == 1
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: armenv_client needs Gymnasium >= 1.1, found gymnasium "
                           "%s at %s: upgrade it" % (version, fake)), r.stderr


def test_a_gymnasium_new_enough_registers_the_ids():
    if GYMNASIUM_PATH is None:
        pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                    "../shared/peers/python)")
    r = import_client(GYMNASIUM_PATH)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "['armenv/Lift-v0']"
