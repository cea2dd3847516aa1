#!/bin/sh
# The installed package, used from outside: installs the build into a fresh prefix, checks that
# nothing installed names the source or build tree, then configures, builds and runs the small
# project in tests/package against it (find_package(armenv), armenv::sim/model/net), and imports
# the installed Python module armenv (when built) from the prefix alone. Registered
# as the ctest `package_test`.
#   package_test.sh BUILD_DIR [SOURCE_DIR]
set -eu
BUILD="$(cd "$1" && pwd)"
ROOT="${2:-$(cd "$(dirname "$0")/../.." && pwd)}"
WORK="$BUILD/package_test"
PREFIX="$WORK/prefix"
rm -rf "$WORK"
mkdir -p "$WORK"

cmake --install "$BUILD" --prefix "$PREFIX" >"$WORK/install.log"
echo "package_test: installed $(find "$PREFIX" -type f | wc -l) files into $PREFIX"
for must in lib/cmake/armenv/armenvConfig.cmake lib/cmake/armenv/armenvTargets.cmake \
            include/armenv/sim.h include/armenv/env/sim/env.h include/armenv/armenv_msgs \
            lib/libarmenv_sim.a share/armenv/models/paper_arm5.xml; do
  if [ ! -e "$PREFIX/$must" ]; then
    echo "package_test: FAILED: $must was not installed" >&2
    exit 1
  fi
done
# relocatable: the package names neither the sources nor the build
if grep -rl -e "$ROOT/" -e "$BUILD/" "$PREFIX/lib/cmake" "$PREFIX/include" >"$WORK/leaks.txt"; then
  echo "package_test: FAILED: installed files name the source or build tree:" >&2
  cat "$WORK/leaks.txt" >&2
  exit 1
fi

# the Python module, when the build has it: installed where Debian's python3 finds it under
# this prefix (PREFIX/lib/python3.X/dist-packages), importable from there alone, outside the tree
if ls "$BUILD"/python/armenv*.so >/dev/null 2>&1; then
  PYDIR="$(/usr/bin/python3 -c 'import sys; print("lib/python%d.%d/dist-packages" % sys.version_info[:2])')"
  ls "$PREFIX/$PYDIR"/armenv*.so >/dev/null 2>&1 || {
    echo "package_test: FAILED: the Python module armenv was not installed in $PREFIX/$PYDIR" >&2
    exit 1
  }
  (cd / && PYTHONPATH="$PREFIX/$PYDIR" /usr/bin/python3 -c "
import armenv, sys
assert armenv.__file__.startswith('$PREFIX/'), armenv.__file__
b = armenv.Batch('$PREFIX/share/armenv/models/paper_arm5.xml', num_envs=2, task='reach')
assert b.reset(seeds=[1, 2]).shape == (2, b.obs_dim)
b.close()
print('package_test: python module armenv imported from', armenv.__file__)") || {
    echo "package_test: FAILED: the installed Python module does not work" >&2
    exit 1
  }
fi

GEN=""
command -v ninja >/dev/null 2>&1 && GEN="-G Ninja"
LAUNCHER=""
command -v ccache >/dev/null 2>&1 && LAUNCHER="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
# shellcheck disable=SC2086
cmake -S "$ROOT/tests/package" -B "$WORK/build" $GEN $LAUNCHER -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PREFIX" >"$WORK/configure.log" 2>&1 || {
  cat "$WORK/configure.log" >&2
  exit 1
}
grep "^-- armenv" "$WORK/configure.log" || true
cmake --build "$WORK/build" -j 2 >"$WORK/build.log" 2>&1 || {
  cat "$WORK/build.log" >&2
  exit 1
}
"$WORK/build/armenv_consumer" "$PREFIX/share/armenv/models"
rm -rf "$WORK"
echo "package_test: passed"
