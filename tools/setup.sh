#!/usr/bin/env bash
# Set up regiontrack on Debian 12: install the Debian packages it needs (only when one is
# missing), configure and build a Release build in build/, then run the main job: the
# 49-robot paper scene. Idempotent. `tools/setup.sh --no-run` stops after the build;
# `tools/setup.sh --packages-only` after the packages (tools/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config git clang-format
  libeigen3-dev libbullet-dev libfcl-dev libyaml-cpp-dev libosmesa6-dev libpng-dev
  libgtest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  libgmock-dev  # not used by our tests, but the GTest CMake package of Debian names its files
  libopenmpi-dev openmpi-bin ffmpeg python3 python3-matplotlib
  python3-numpy python3-dev pybind11-dev python3-pybind11 python3-pytest
  libssl-dev  # SHA-256 of run-directory manifests (app/common/output_writer.cpp)
  mkdocs mkdocs-material  # the documentation site (tools/docs.sh)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ "${1:-}" = "--packages-only" ] && exit 0

jobs=$(nproc 2>/dev/null || echo 2)
launcher=()
# ccache, when installed, makes rebuilds of an unchanged tree (or a second checkout) nearly free.
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DREGIONTRACK_WARNINGS_AS_ERRORS=ON "${launcher[@]}" >/dev/null
cmake --build build -j "$jobs"
app/python/install_pth.sh build  # `import regiontrack` for every python3 (docs/reference/python.md)

if [ "${1:-}" != "--no-run" ]; then
  # The main job: the paper's 49-robot 2D scene with the proposed controller.
  build/app/regiontrack run --out runs/paper2d-proposed
fi
