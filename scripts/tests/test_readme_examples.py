"""The README's first Python example, its LCM twin and its first C++ example run as written.

test_first_python_example (ctest readme_examples_py): the first ```python block of README.md
must start within the README's first 150 lines and needs no server (the in-process module); it
runs from the project's root under /usr/bin/python3 and must exit 0 printing its line.

test_lcm_python_example (the network-namespace stage, scripts/tests.d/40-net.sh): the first
```python block just after a ```sh block that starts a server (the one it talks to): the server is started from
the project's root, then the Python block runs there and must print the same line as the first
example (the server and the module are one backend).

test_first_cpp_example (ctest readme_examples_py): the first ```cpp block and the first
```cmake block after it are written into a project of their own (the source file under the name
the cmake block's add_executable gives it), built against the build installed into a fresh
prefix (cmake --install, as scripts/tests/package_test.sh does), and run from the project's root;
it must exit 0 printing its line.

Both take the build from $ARMENV_BUILD_DIR (default build/): a command written as build/bin/...
runs from there.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.abspath(os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build")))
README = os.path.join(ROOT, "README.md")
# where the README's Python example must start (issue 28: within the README's first 150 lines)
MAX_PYTHON_EXAMPLE_LINE = 150
# what both examples print last (README: "episode over after N steps: reward R, success S")
EPISODE_LINE = re.compile(r"^episode over after \d+ steps: reward -?\d+\.\d+, success \S+$", re.M)
# s a server may take to load the paper arm and announce itself on a loaded machine
SERVER_START_S = 60


def blocks():
    """() => [(language, first line number of the code, code)] of README.md's fenced blocks."""
    with open(README, encoding="utf-8") as f:
        lines = f.read().split("\n")
    out, lang, start, body = [], None, 0, []
    for n, line in enumerate(lines, 1):
        m = re.match(r"^```\s*([\w+-]*)\s*$", line)
        if m and lang is None:
            lang, start, body = m.group(1) or "text", n + 1, []
        elif line.strip() == "```" and lang is not None:
            out.append((lang, start, "\n".join(body) + "\n"))
            lang = None
        elif lang is not None:
            body.append(line)
    assert lang is None, "README.md: the ```%s block at line %d is never closed" % (lang, start)
    return out


def first(lang_names, after=0):
    """(languages, index to search from) => (index, line, code) of the first block in one of them"""
    for k, (lang, line, code) in enumerate(blocks()):
        if k >= after and lang in lang_names:
            return k, line, code
    pytest.fail("README.md has no ```%s block" % lang_names[0])


def as_built(command):
    """(a command written from the project's root) => the same with build/ the build in use"""
    return re.sub(r"(^|\s)build/", lambda m: m.group(1) + BUILD + "/", command)


def run_python(code, line):
    """(a README Python block, its line) => its stdout; it must exit 0 printing the episode line"""
    env = dict(os.environ, ARMENV_BUILD_DIR=BUILD)
    run = subprocess.run(["/usr/bin/python3", "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=300, env=env)
    assert run.returncode == 0, "README.md's Python example (line %d) failed:\n%s%s" % (
        line, run.stdout, run.stderr)
    found = EPISODE_LINE.search(run.stdout)
    assert found, "unexpected output: %r" % run.stdout
    print(run.stdout, end="")
    return found.group(0)


def test_first_python_example():
    k, line, code = first(("python",))
    assert line <= MAX_PYTHON_EXAMPLE_LINE, (
        "README.md: the first Python example starts at line %d, after line %d"
        % (line, MAX_PYTHON_EXAMPLE_LINE))
    assert os.path.isdir(os.path.join(BUILD, "python")), "build first: no %s/python" % BUILD
    printed = run_python(code, line)
    # the README says what it prints
    with open(README, encoding="utf-8") as f:
        assert "`%s`" % printed in f.read(), "README.md does not quote the line it prints: %s" % printed


def test_lcm_python_example():
    all_blocks = blocks()
    k = next((i for i in range(1, len(all_blocks))
              if all_blocks[i][0] == "python" and all_blocks[i - 1][0] == "sh"
              and " serve " in all_blocks[i - 1][2]), None)
    assert k is not None, "README.md: no ```python block after a ```sh block starting a server"
    line, code = all_blocks[k][1], all_blocks[k][2]
    shell = all_blocks[k - 1][2]
    commands = [c.split("#")[0].strip() for c in shell.split("\n") if c.split("#")[0].strip()]
    assert len(commands) == 1 and commands[0].endswith("&") and " serve " in commands[0], \
        "README.md: the block before the LCM Python example is not one `armenv serve ... &`: %r" % shell
    name = re.search(r"--name\s+(\S+)", commands[0])
    assert name, "README.md: the example's server has no --name: %r" % commands[0]
    server_cmd = as_built(commands[0][:-1].strip())
    assert os.path.isfile(os.path.join(BUILD, "bin", "armenv")), "build first: no %s/bin/armenv" % BUILD
    server = subprocess.Popen(["sh", "-c", "exec " + server_cmd], cwd=ROOT, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        # the server is up once `armenv agent --name NAME` gets a step answered
        deadline = time.monotonic() + SERVER_START_S
        while True:
            probe = subprocess.run([os.path.join(BUILD, "bin", "armenv"), "agent", "--policy", "zero",
                                    "--envs", "1", "--steps", "1", "--name", name.group(1)],
                                   capture_output=True, text=True, timeout=SERVER_START_S)
            if probe.returncode == 0:
                break
            assert server.poll() is None, "the README's server exited: %s" % server.stdout.read()
            assert time.monotonic() < deadline, "the README's server never answered: %s" % probe.stderr
            time.sleep(0.5)
        printed = run_python(code, line)
        with open(README, encoding="utf-8") as f:
            assert "`%s`" % printed in f.read(), "README.md does not quote the line: %s" % printed
    finally:
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def test_first_cpp_example(tmp_path):
    k, line, source = first(("cpp", "c++"))
    _, _, cmake = first(("cmake",), after=k + 1)
    target = re.search(r"add_executable\(\s*([\w-]+)\s+([\w.-]+\.(?:cc|cpp|cxx))\s*\)", cmake)
    assert target, "README.md: the cmake block after the C++ example has no add_executable(NAME FILE)"
    assert os.path.isfile(os.path.join(BUILD, "cmake_install.cmake")), "build first: %s" % BUILD
    prefix, src, build = tmp_path / "prefix", tmp_path / "src", tmp_path / "build"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(cmake, encoding="utf-8")
    (src / target.group(2)).write_text(source, encoding="utf-8")

    def run(cmd, **kw):
        r = subprocess.run(cmd, capture_output=True, text=True, **kw)
        assert r.returncode == 0, "%s failed:\n%s%s" % (" ".join(map(str, cmd)), r.stdout, r.stderr)
        return r

    run(["cmake", "--install", BUILD, "--prefix", str(prefix)])
    configure = ["cmake", "-S", str(src), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                 "-DCMAKE_PREFIX_PATH=%s" % prefix]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    if shutil.which("ccache"):
        configure += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"]
    run(configure)
    run(["cmake", "--build", str(build), "-j", "2"])
    r = run([str(build / target.group(1))], cwd=ROOT, timeout=300)
    assert EPISODE_LINE.search(r.stdout), "unexpected output of the C++ example: %r" % r.stdout
    print(r.stdout, end="")


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
