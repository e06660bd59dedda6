#!/usr/bin/env bash
# Installs the Debian packages gfxcore builds against. Idempotent: when every
# package is already installed it only runs dpkg-query and exits (well under a second).
# Works on Debian 12 (Embree 3.13) and Debian 13 (Embree 4.x); the package names are the same.
#   bash scripts/install-deps.sh             what building, testing and benchmarking need
#   bash scripts/install-deps.sh --browser   only the headless browser of the dashboard's test
#                                            (which runs it; large, so no other path pays for it)
set -euo pipefail

packages=(
  # toolchain and Python
  build-essential cmake ninja-build pkg-config git python3 python3-dev python3-venv
  # the design card
  libembree-dev libglm-dev libopenimageio-dev libtinygltf-dev
  libbenchmark-dev libgtest-dev libtbb-dev
  # Mesa llvmpipe, the peer the rasterizer is compared with (headless EGL)
  libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri
  # objdump, for the test that keeps AVX code inside the AVX2 kernels
  binutils
  # Chart.js, inlined into the benchmark dashboard
  libjs-chart.js
)
if [ "${1:-}" = --browser ]; then
  # Without fonts headless chromium draws text as boxes.
  packages=(chromium fonts-dejavu-core)
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
