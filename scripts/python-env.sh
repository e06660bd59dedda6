#!/usr/bin/env bash
# Creates (once) the project's virtual environment in .venv and installs what building
# and testing gfxcore needs from PyPI. Quick when everything is already there.
# Usage: source scripts/python-env.sh   (sets PY to the venv's python, defines install_gfxcore)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
  # Debian's interpreter, whose python3-dev and python3-venv install-deps.sh installed, not
  # whatever python3 comes first on PATH (a pyenv or conda one on developers' machines).
  base=/usr/bin/python3
  [ -x "$base" ] || base=$(command -v python3)
  "$base" -m venv "$venv"
fi
PY="$venv/bin/python"
# moderngl and PyOpenGL drive Mesa llvmpipe for the rasterizer's peer comparison; playwright
# drives Debian's chromium for the dashboard's test (it downloads no browser of its own here).
requirements=(scikit-build-core nanobind numpy pytest mypy cmake ninja moderngl PyOpenGL playwright)
if ! "$PY" -c "import scikit_build_core, nanobind, numpy, pytest, mypy, cmake, ninja, moderngl, OpenGL, playwright" \
    2>/dev/null; then
  echo "python-env: installing ${requirements[*]} into $venv"
  "$PY" -m pip install -q --disable-pip-version-check "${requirements[@]}"
fi
export PATH="$venv/bin:$PATH"

# install_gfxcore BUILD_DIR [CMAKE_OPTION=VALUE ...]: builds gfxcore in BUILD_DIR and installs
# it into the venv. pip -v shows the CMake build's own progress lines; the settings use the long
# --config-settings form because the pip that Debian 12's python3-venv brings (23.0.1) has no -C.
install_gfxcore() {
  local settings=(--config-settings=build-dir="$1")
  shift
  local option
  for option in "$@"; do settings+=(--config-settings=cmake.define."$option"); done
  "$PY" -m pip install -v --disable-pip-version-check --no-build-isolation "${settings[@]}" "$root"
}
