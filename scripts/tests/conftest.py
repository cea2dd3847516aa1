"""pytest set-up shared by the client tests: Gymnasium's location (not part of the project).

Gymnasium is looked for, in order, in $ARMENV_GYMNASIUM_PATH, in ../shared/peers/python
relative to the repository root, and among the installed packages. When it is found it is put on
sys.path before armenv_client is imported, so the client's classes are Gymnasium's; the tests
that need it skip, saying why, when it is nowhere.
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def gymnasium_path():
    """() => the folder holding the gymnasium package, or None (then it may still be installed)."""
    for c in (os.environ.get("ARMENV_GYMNASIUM_PATH"),
              os.path.join(ROOT, "..", "shared", "peers", "python")):
        if c and os.path.isfile(os.path.join(c, "gymnasium", "__init__.py")):
            return os.path.abspath(c)
    return None


GYMNASIUM_PATH = gymnasium_path()
if GYMNASIUM_PATH and GYMNASIUM_PATH not in sys.path:
    sys.path.insert(0, GYMNASIUM_PATH)
sys.path.insert(0, os.path.join(ROOT, "scripts"))


def require_module():
    """() => the build folder ($ARMENV_BUILD_DIR, else ROOT/build), its python/ folder put on
    sys.path; the calling test module skipped, saying why, when the compiled module armenv is
    not there."""
    import pytest
    build = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
    sys.path.insert(0, os.path.join(build, "python"))
    try:
        import armenv  # noqa: F401
    except ImportError as e:
        pytest.skip("the module armenv is not built in %s/python (%s; it needs pybind11-dev and "
                    "python3-dev)" % (build, e), allow_module_level=True)
    return build
