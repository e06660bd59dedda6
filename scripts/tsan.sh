#!/usr/bin/env bash
# ThreadSanitizer run of the concurrency tests (tests/cpp/test_threads.cpp) in their own
# small tree, build/tsan: libgfxcore and that one test binary, nothing else (no Python
# module, no benchmarks, no other tests). Any report fails: halt_on_error stops the test at
# the first one with a non-zero exit.
#
# oneTBB hands tasks between threads through code TSan cannot see in Debian's build, so
# every parallel_for body would race with its caller (false reports in gfxcore frames that
# no suppression can separate from real ones). The run therefore loads an instrumented
# libtbb.so.12 built here from the Debian source of the installed libtbb-dev (same version,
# same ABI; built once, kept in build/tsan/onetbb). Embree stays uninstrumented (it only
# hides its own accesses); .ci/tsan.supp names what remains inside the uninstrumented
# libraries.
#   bash scripts/tsan.sh                                   configure, build, run
#   bash scripts/tsan.sh --gtest_filter='SceneThreads*'    extra arguments go to the test
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
start=$(date +%s)
root=$PWD
tbb=$root/build/tsan/onetbb
version=$(dpkg-query -W -f='${Version}' libtbb-dev)
if [ "$(cat "$tbb/version" 2>/dev/null)" != "$version" ]; then
  echo "tsan: building an instrumented oneTBB $version"
  rm -rf "$tbb" && mkdir -p "$tbb/apt/lists/partial" "$tbb/src"
  # The source archives of the host's own apt sources (deb822 or one-line), so that nothing
  # here names a host.
  key=/usr/share/keyrings/debian-archive-keyring.gpg
  {
    awk '/^URIs:/ {sub(/^URIs:[ \t]*/, ""); uris = $0} /^Suites:/ {sub(/^Suites:[ \t]*/, ""); suites = $0}
         /^$/ {flush()} END {flush()}
         function flush(  u, s, nu, ns, i, j) {
           if (uris == "" || suites == "") return
           nu = split(uris, u, " "); ns = split(suites, s, " ")
           for (i = 1; i <= nu; i++) for (j = 1; j <= ns; j++) printf "%s %s\n", u[i], s[j]
           uris = suites = ""
         }' /etc/apt/sources.list.d/*.sources 2>/dev/null || true
    awk '$1 == "deb" && $2 !~ /^\[/ {print $2, $3}' /etc/apt/sources.list 2>/dev/null || true
  } | grep -E '/debian(-security)?/? ' | sort -u |
    while read -r uri suite; do echo "deb-src [signed-by=$key] $uri $suite main"; done >"$tbb/apt/sources.list"
  [ -s "$tbb/apt/sources.list" ] || { echo "tsan: no Debian archive in the host's apt sources" >&2; exit 1; }
  apt=(-o Dir::Etc::SourceList="$tbb/apt/sources.list" -o Dir::Etc::SourceParts=/dev/null
       -o Dir::State::Lists="$tbb/apt/lists" -o APT::Sandbox::User=root)
  apt-get "${apt[@]}" update -qq
  (cd "$tbb/apt" && apt-get "${apt[@]}" source --download-only -qq "onetbb=$version")
  tar -xf "$tbb"/apt/onetbb_*.orig.tar.* -C "$tbb/src" --strip-components=1
  cmake -S "$tbb/src" -B "$tbb/build" -G Ninja -DCMAKE_POLICY_VERSION_MINIMUM=3.5 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread -DTBB_TEST=OFF -DTBB_STRICT=OFF \
    -DTBBMALLOC_BUILD=OFF -DTBB_DISABLE_HWLOC_AUTOMATIC_SEARCH=ON >/dev/null
  cmake --build "$tbb/build" --target tbb
  mkdir -p "$tbb/lib" && cp -P "$tbb"/build/*/libtbb.so* "$tbb/lib/"
  echo "$version" >"$tbb/version"
fi
cmake -S . -B build/tsan -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DGFXCORE_SANITIZE=thread \
  -DGFXCORE_BUILD_TESTS=ON -DGFXCORE_BUILD_PYTHON=OFF -DGFXCORE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/tsan --target test_threads
test=build/tsan/tests/cpp/test_threads
export LD_LIBRARY_PATH="$tbb/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
if ! ldd "$test" | grep -q "libtbb.so.12 => $tbb/lib/"; then
  echo "tsan: $test does not load the instrumented libtbb from $tbb/lib" >&2
  exit 1
fi
echo "tsan: built in $(( $(date +%s) - start )) s; running test_threads"
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/.ci/tsan.supp" "$test" "$@"
echo "tsan: clean after $(( $(date +%s) - start )) s"
