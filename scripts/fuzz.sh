#!/usr/bin/env bash
# Coverage-guided fuzzing of gfxcore::io (issue 22): installs clang and its libFuzzer
# runtime, builds the fuzz targets of tests/fuzz under ASan + UBSan in build/fuzz, and runs
# each target for SECONDS (default 60) from the seed corpus, printing libFuzzer's final
# stats. Exits non-zero when a target finds a crash (reproducer in build/fuzz/artifacts/),
# unless FUZZ_ALLOW_CRASH=1. Idempotent; Debian 12 (clang 14) and 13 (clang 19).
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (targets: gltf image; default both)
# FUZZ_ARGS adds libFuzzer flags (e.g. FUZZ_ARGS=-detect_leaks=0 to look past a known leak).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(gltf image)

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive

bash scripts/install-deps.sh
# clang, then the compiler-rt (libFuzzer, sanitizers) of clang's own major version, whose
# package name carries it (libclang-rt-14-dev on Debian 12, libclang-rt-19-dev on 13).
# nlohmann-json3-dev: tinygltf's JSON parser, compiled into the instrumented tinygltf.
installed() { [ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null || true)" = installed ]; }
if ! installed clang || ! installed nlohmann-json3-dev; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends clang nlohmann-json3-dev >/dev/null
fi
major=$(clang --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -n1)
if ! installed "libclang-rt-${major}-dev"; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "libclang-rt-${major}-dev" >/dev/null
fi
echo "fuzz: clang ${major} ($(clang --version | head -n1))"

build=build/fuzz
cmake -S . -B "$build" -G Ninja \
  -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DGFXCORE_SANITIZE=fuzzer-no-link,address,undefined \
  -DGFXCORE_BUILD_FUZZERS=ON -DGFXCORE_BUILD_TESTS=OFF \
  -DGFXCORE_BUILD_PYTHON=OFF -DGFXCORE_BUILD_BENCHMARKS=OFF -DGFXCORE_WITH_EMBREE=OFF >/dev/null
cmake --build "$build" --target "${targets[@]/#/fuzz_}"

mkdir -p "$build/artifacts"
# ASan's leak check stays on: a leak on malformed input is a finding like any other.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/.ci/lsan.supp}
status=0
for t in "${targets[@]}"; do
  # The live corpus grows in build/fuzz; the committed seeds stay read-only. One process, one
  # thread (libFuzzer's default: -jobs would fork workers that log to ./fuzz-N.log).
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  echo "fuzz: $t for ${seconds} s"
  set +e
  "$build/tests/fuzz/fuzz_$t" "$corpus" "tests/fuzz/corpus/$t" "${dict[@]}" \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$t-" ${FUZZ_ARGS:-} 2>"$build/fuzz_$t.log"
  rc=$?
  set -e
  # libFuzzer's closing figures: its last status line and the final stats.
  grep -E '^#[0-9]+.*(DONE|INITED|pulse|NEW|REDUCE)' "$build/fuzz_$t.log" | tail -n1 || true
  grep -E '^stat::' "$build/fuzz_$t.log" || true
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $t FAILED (exit $rc); report in $build/fuzz_$t.log, reproducer:" >&2
    grep -E 'Test unit written to' "$build/fuzz_$t.log" >&2 || true
    grep -E '^(==[0-9]+==ERROR|SUMMARY)' "$build/fuzz_$t.log" | head -n2 >&2 || true
    status=1
  fi
done
if [ "$status" -ne 0 ] && [ "${FUZZ_ALLOW_CRASH:-0}" = 1 ]; then
  echo "fuzz: a target found a crash; FUZZ_ALLOW_CRASH=1, so exit 0" >&2
  status=0
fi
exit "$status"
