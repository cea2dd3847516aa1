"""Checks scripts/install_deps.sh's package list against what the build, the tests and the
scripts really use on this machine (a fresh Debian 12 has only the `required` packages of a
minbase system, so anything else a stage touches must come from the list or its dependencies).

What is checked, each resolved to the Debian package that owns it (`dpkg -S`):
  - every system header the build compiled against (`ninja -t deps` of the build tree),
  - every shared library the built programs and the Python module load (`ldd`), and the libraries loaded at run time
    with dlopen (EGL and Mesa's software driver),
  - the commands the scripts run, clang's sanitizer and fuzzer runtimes, the locale sources the
    locale tests compile, the Python modules the Python tests and agents import.
An owner must be a listed package, a dependency of one (Depends and Pre-Depends, recursively,
as `apt-get install --no-install-recommends` pulls them in), or of priority `required`.
Every listed package must also be known to apt. Exit 1 with one line per problem.

(build dir) => exit code
"""
import glob
import importlib
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# commands the scripts and tests run (scripts/*.sh, scripts/tests.d/*.sh, tests that shell out)
COMMANDS = ["cmake", "ninja", "c++", "g++", "pkg-config", "clang", "clang++", "lcm-gen",
            "lcm-logger", "check_urdf", "ffmpeg", "ip", "unshare", "timeout", "localedef",
            "dpkg-query", "apt-get"]
# files loaded at run time or by the compiler driver, globbed
RUNTIME_FILES = [
    "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a",
    "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.asan-x86_64.a",
    "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.ubsan_standalone-x86_64.a",
    "/usr/lib/*-linux-gnu/libEGL.so.1",
    "/usr/lib/*-linux-gnu/libEGL_mesa.so.0",
    "/usr/lib/*-linux-gnu/dri/swrast_dri.so",
    "/usr/share/i18n/locales/de_DE",
    "/usr/share/i18n/charmaps/UTF-8.gz",
]
# Python modules imported by scripts/ (the client, agents, plots, tests) and by Gymnasium
MODULES = ["numpy", "yaml", "matplotlib", "h5py", "pytest", "torch", "cloudpickle", "typing_extensions"]


def listed_packages():
    out = subprocess.run(["sh", os.path.join(ROOT, "scripts", "install_deps.sh"), "--list"],
                         check=True, capture_output=True, text=True).stdout
    return [p for p in out.split() if p]


def dependency_closure(packages):
    """(package names) => every package they pull in through Depends/Pre-Depends, themselves
    included; virtual packages resolve to all their providers."""
    out = subprocess.run(
        ["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
         "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances"] + packages,
        check=True, capture_output=True, text=True).stdout
    closure = set()
    for line in out.splitlines():
        # "pkg", "  Depends: pkg", "  PreDepends: <virtual>" and provider lines "    pkg"
        words = line.split()
        if words:
            closure.add(words[-1].strip("<>").split(":")[0])
    return closure


def required_packages():
    out = subprocess.run(["dpkg-query", "-W", "-f=${Package} ${Priority} ${Essential}\n"],
                         check=True, capture_output=True, text=True).stdout
    req = set()
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 2 and (f[1] == "required" or (len(f) >= 3 and f[2] == "yes")):
            req.add(f[0])
    return req


def owners(paths):
    """(absolute paths) => {path: owning package}; paths no package owns are left out.
    With usrmerge a file may be registered under /lib or /usr/lib, and symlinks under either
    name: each is tried, in one batched dpkg -S call per round."""
    result = {}
    rounds = [lambda p: [p], lambda p: [os.path.realpath(p)], alternates]
    for names in rounds:
        todo = {c: p for p in paths if p not in result for c in names(p)}
        if not todo:
            break
        r = subprocess.run(["dpkg", "-S"] + sorted(todo), capture_output=True, text=True)
        for line in r.stdout.splitlines():
            if line.startswith("diversion") or ": " not in line:
                continue
            pkgs, path = line.split(": ", 1)
            if path in todo and todo[path] not in result:
                result[todo[path]] = pkgs.split(",")[0].split(":")[0].strip()
    return result


def alternates(path):
    """(path) => its other names under usrmerge (/usr/bin/x <-> /bin/x, likewise sbin, lib)."""
    out = []
    for p in dict.fromkeys([path, os.path.realpath(path)]):
        for top in ("bin", "sbin", "lib", "lib64"):
            if p.startswith("/usr/%s/" % top):
                out.append(p[len("/usr"):])
            elif p.startswith("/%s/" % top):
                out.append("/usr" + p)
    return out


def build_headers(build):
    if not os.path.exists(os.path.join(build, ".ninja_deps")):
        return None
    out = subprocess.run(["ninja", "-C", build, "-t", "deps"], check=True,
                         capture_output=True, text=True).stdout
    headers = set()
    for line in out.splitlines():
        p = line.strip()
        if p.startswith("/usr/") and not p.startswith(ROOT):
            headers.add(os.path.normpath(p))
    return headers


def loaded_libraries(build):
    """(build dir) => the shared libraries its programs and the Python module armenv
    (build/python/armenv*.so) load."""
    libs = set()
    for exe in glob.glob(os.path.join(build, "bin", "*")) + \
            glob.glob(os.path.join(build, "python", "armenv*.so")):
        if not os.access(exe, os.X_OK) or os.path.isdir(exe):
            continue
        r = subprocess.run(["ldd", exe], capture_output=True, text=True)
        for line in r.stdout.splitlines():
            if "=>" in line:
                target = line.split("=>", 1)[1].split("(")[0].strip()
                if target.startswith("/"):
                    libs.add(target)
    return libs


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
    problems = []
    listed = listed_packages()
    known = subprocess.run(["apt-cache", "show", "--no-all-versions"] + listed,
                           capture_output=True, text=True).stdout
    known_names = {l.split(":", 1)[1].strip() for l in known.splitlines()
                   if l.startswith("Package:")}
    for p in listed:
        if p not in known_names:
            problems.append("install list: %s is not a package apt knows" % p)
    allowed = dependency_closure(listed) | required_packages()

    needs = {}  # path => what needs it
    headers = build_headers(build)
    if headers is None:
        print("install-list: no ninja deps in %s: headers not checked" % build)
    else:
        for h in headers:
            needs[h] = "header " + h
    for lib in loaded_libraries(build):
        needs[lib] = "library " + lib
    for cmd in COMMANDS:
        path = shutil.which(cmd)
        if path is None:
            problems.append("command %s: not found (which package provides it?)" % cmd)
        else:
            needs[path] = "command " + cmd
    for pattern in RUNTIME_FILES:
        found = glob.glob(pattern)
        if not found:
            problems.append("file %s: not found" % pattern)
        for f in found:
            needs[f] = "file " + f
    for mod in MODULES:
        try:
            m = importlib.import_module(mod)
            needs[os.path.realpath(m.__file__)] = "python module " + mod
        except Exception as e:  # noqa: BLE001 - the report names it
            problems.append("python module %s: cannot import (%s)" % (mod, e))

    owned = owners(sorted(needs))
    for path, what in sorted(needs.items(), key=lambda kv: kv[1]):
        pkg = owned.get(path)
        if pkg is None:
            problems.append("%s: no Debian package owns it" % what)
        elif pkg not in allowed:
            problems.append("%s: from package %s, which install_deps.sh neither lists nor pulls in"
                            % (what, pkg))
    for p in problems:
        print("install-list: " + p)
    print("install-list: %d packages listed, %d needs checked (%d headers), %d problems"
          % (len(listed), len(needs), len(headers or ()), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
