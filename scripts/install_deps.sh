#!/bin/sh
# Installs armenv's build and run dependencies from Debian 12's archive when any is missing.
# Uses sudo when not root. Safe to run repeatedly: it does nothing when all are present.
set -eu

# every package a stage of scripts/test.sh or scripts/demo.sh needs; scripts/tests.d/05-install-list.sh
# checks this list against what the build, the tests and the scripts really use
PACKAGES="cmake ninja-build g++ pkg-config clang libclang-rt-14-dev \
  libmujoco-dev libeigen3-dev liblcm-dev liblcm-bin liburdfdom-dev liburdfdom-tools \
  libgtest-dev googletest libbenchmark-dev libyaml-cpp-dev libtinyxml2-dev nlohmann-json3-dev \
  libhdf5-dev libglib2.0-dev libqhull-dev liborocos-kdl-dev libssl-dev \
  libegl-dev libegl-mesa0 libgl1-mesa-dri libpng-dev ffmpeg iproute2 locales \
  pybind11-dev python3-dev \
  python3-numpy python3-yaml python3-matplotlib python3-h5py python3-pytest python3-torch \
  python3-cloudpickle python3-typing-extensions"

if [ "${1:-}" = "--list" ]; then
  for p in $PACKAGES; do echo "$p"; done
  exit 0
fi

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0

echo "install_deps: installing:$missing" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install_deps: not root and no sudo; install these packages:$missing" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
