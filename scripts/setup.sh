#!/usr/bin/env bash
# Installs what traytwin needs from Debian 12's packages and builds it (Release, 2 jobs).
#
#   scripts/setup.sh            packages, then build everything (tool, tests, benchmarks)
#   scripts/setup.sh traytwin   packages, then build only the traytwin tool
#   scripts/setup.sh --training also python3-torch and python3-pil, for the optional step of
#                               training the detector (scripts/train_detector.py)
#   scripts/setup.sh --packages-only  packages only, no build
#
# Idempotent: packages already installed are left alone and nothing is printed for them.
# Run as root, or as a user who may sudo.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake g++ make pkg-config
  libmujoco-dev libqhull-dev                                      # MuJoCo 2.2.2
  libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev libosmesa6-dev   # headless OpenGL
  libopencv-dev libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libpcl-dev                                                      # the PCL baseline benchmark
  python3-matplotlib                                              # campaign report plots
  python3-dev pybind11-dev python3-numpy python3-pytest           # the Python module and its tests
  chromium                                                        # the HTML report's browser test
  clang libclang-rt-14-dev llvm-14                                # fuzzing (scripts/fuzz.sh)
  clang-format-14                                                 # the format check (tests)
)

if [[ "${1:-}" == "--training" ]]; then
  PACKAGES+=(python3-torch python3-pil)
  shift
fi
packages_only=0
if [[ "${1:-}" == "--packages-only" ]]; then
  packages_only=1
  shift
fi

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "setup: need root to install: ${missing[*]}" >&2; exit 1; }
    SUDO=sudo
  else
    SUDO=
  fi
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

((packages_only)) && exit 0

BUILD_DIR=${TRAYTWIN_BUILD_DIR:-build}
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DTRAYTWIN_WERROR="${TRAYTWIN_WERROR:-OFF}" >/dev/null
fi
if (($#)); then
  cmake --build "$BUILD_DIR" -j2 --target "$@"
else
  cmake --build "$BUILD_DIR" -j2
fi
