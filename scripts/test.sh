#!/usr/bin/env bash
# The test command: installs everything, builds libgfxcore, the Python module, the C++
# tests and the benchmarks in one CMake tree (through pip, so the wheel that is tested
# is the one that was built), then runs ctest and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
source scripts/python-env.sh
echo "test: building (pip install . with tests and benchmarks)"
install_gfxcore build/test GFXCORE_BUILD_TESTS=ON GFXCORE_BUILD_BENCHMARKS=ON
echo "test: ctest"
ctest --test-dir build/test --output-on-failure
echo "test: pytest"
# pytest exits 5 when it collects no test: that is a failure here, as is any other non-zero code.
set +e
"$PY" -m pytest tests/python -q
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "test: pytest collected no tests" >&2
fi
exit "$rc"
