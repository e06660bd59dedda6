#!/usr/bin/env bash
# Creates (once) the project's virtual environment in .venv and installs what building
# and testing gfxcore needs from PyPI. Quick when everything is already there.
# Usage: source scripts/python-env.sh   (sets PY to the venv's python)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
PY="$venv/bin/python"
# moderngl and PyOpenGL drive Mesa llvmpipe for the rasterizer's peer comparison.
requirements=(scikit-build-core nanobind numpy pytest mypy cmake ninja moderngl PyOpenGL)
if ! "$PY" -c "import scikit_build_core, nanobind, numpy, pytest, mypy, cmake, ninja, moderngl, OpenGL" 2>/dev/null; then
  "$PY" -m pip install -q --disable-pip-version-check "${requirements[@]}"
fi
export PATH="$venv/bin:$PATH"
