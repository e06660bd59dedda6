#!/usr/bin/env bash
# The main job: installs everything, builds gfxcore into .venv, renders the default scene (gfxcore render).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
source scripts/python-env.sh
echo "main: building and installing gfxcore (pip install .)"
install_gfxcore build/main
gfxcore info
out="$PWD/gfxcore-render.png"
gfxcore render -o "$out"
echo "main: the image is $out"
