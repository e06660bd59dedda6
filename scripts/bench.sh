#!/usr/bin/env bash
# Every benchmark and peer comparison, in one run: builds as scripts/test.sh does (same
# tree, Release), runs the Google Benchmark suites and the peers (NumPy for the vertex stage,
# Mesa llvmpipe for the rasterizer and the shading pass, gfxcore's Embree backend inside
# bench_bvh and in bvh_scenes.py, which covers the ray tracing issue's scenes S1-S3 from
# Python), appends the run to benchmarks/history/<machine>.jsonl and rebuilds the dashboard.
#   bash scripts/bench.sh            all suites (about 10 minutes on 2 cores)
#   bash scripts/bench.sh raster     some suites: transform, raster, shading, bvh, render
# (render: frame times of gfxcore render's three modes, benchmarks/render_frames.py)
# Raw outputs go to build/bench/; the result format is benchmarks/results.py's.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
source scripts/python-env.sh
install_gfxcore build/test GFXCORE_BUILD_TESTS=ON GFXCORE_BUILD_BENCHMARKS=ON
out=build/bench
mkdir -p "$out"
# A run folds in only what it wrote itself.
rm -f "$out"/*.json
"$PY" benchmarks/results.py context "$out/context.json"
bin=build/test/benchmarks
suites=(${@:-transform raster shading bvh render})
for suite in "${suites[@]}"; do
  echo "bench: $suite"
  if [ "$suite" = render ]; then
    "$PY" benchmarks/render_frames.py --results "$out/render_frames.results.json"
    continue
  fi
  "$bin/bench_$suite" --benchmark_out="$out/bench_$suite.json" --benchmark_out_format=json
  case "$suite" in
    transform) "$PY" benchmarks/peers/transform_numpy.py --results "$out/transform_numpy.results.json" ;;
    raster) "$PY" benchmarks/peers/raster_llvmpipe.py bench --bench-binary "$bin/bench_raster" \
      --results "$out/raster_llvmpipe.results.json" ;;
    bvh) "$PY" benchmarks/bvh_scenes.py --results "$out/bvh_scenes.results.json" ;;
  esac
done
history=$("$PY" benchmarks/results.py record "$out" --suites "${suites[@]}")
echo "bench: run appended to $history"
"$PY" benchmarks/dashboard/build.py
