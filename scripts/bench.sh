#!/usr/bin/env bash
# Every benchmark and peer comparison, in one run: builds as scripts/test.sh does (same
# tree, Release), then writes Google Benchmark JSON to build/bench/ and prints the peers'
# side-by-side ratios (NumPy for the vertex stage, Mesa llvmpipe for the rasterizer; the
# Embree backend runs inside bench_bvh itself and in bvh_scenes.py, which covers the ray
# tracing issue's scenes S1-S3 from Python).
#   bash scripts/bench.sh            all suites (about 10 minutes on 2 cores)
#   bash scripts/bench.sh raster     one suite: transform, raster, shading, bvh, render
# (render: frame times of gfxcore render's three modes, benchmarks/render_frames.py)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
source scripts/python-env.sh
install_gfxcore build/test GFXCORE_BUILD_TESTS=ON GFXCORE_BUILD_BENCHMARKS=ON
out=build/bench
mkdir -p "$out"
bin=build/test/benchmarks
suites=("${@:-transform raster shading bvh render}")
for suite in ${suites[*]}; do
  echo "bench: $suite"
  if [ "$suite" = render ]; then
    "$PY" benchmarks/render_frames.py --json "$out/render_frames.json"
    continue
  fi
  "$bin/bench_$suite" --benchmark_out="$out/bench_$suite.json" --benchmark_out_format=json
  case "$suite" in
    transform) "$PY" benchmarks/peers/transform_numpy.py ;;
    raster) "$PY" benchmarks/peers/raster_llvmpipe.py bench --bench-binary "$bin/bench_raster" ;;
    bvh) "$PY" benchmarks/bvh_scenes.py ;;
  esac
done
echo "bench: JSON in $out/"
