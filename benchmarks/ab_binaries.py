"""Alternates two builds' own benchmark binaries (say bench_raster of a parent commit and of
this tree) round by round, so both see the same machine load, and prints per benchmark
the median time of each build and the median of the per-round ratios B / A.

For builds whose libraries are not ABI-compatible (ab_draws.py pairs two libgfxcore.so
through one server, which needs the same DrawCall layout).

  python3 benchmarks/ab_binaries.py A/bench_raster B/bench_raster --rounds 6 \
      --filter 'BM_raster/(W1_small|W2_lambert)/avx2/threads:2'
"""

import argparse
import json
import statistics
import subprocess
import sys


def run(binary, flt, repetitions, min_time):
    out = subprocess.run(
        [binary, f"--benchmark_filter={flt}", f"--benchmark_repetitions={repetitions}",
         f"--benchmark_min_time={min_time}", "--benchmark_format=json"],
        check=True, capture_output=True, text=True).stdout
    times = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "iteration":
            times.setdefault(b["run_name"], []).append(b["real_time"])
    return {name: statistics.median(t) for name, t in times.items()}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--filter", required=True)
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--repetitions", type=int, default=3)
    p.add_argument("--min-time", default="0.5")
    args = p.parse_args()
    a, b = {}, {}
    for r in range(args.rounds):
        # Which build goes first alternates too, against drift within a round.
        first, second = (args.a, args.b) if r % 2 == 0 else (args.b, args.a)
        res = {first: run(first, args.filter, args.repetitions, args.min_time)}
        res[second] = run(second, args.filter, args.repetitions, args.min_time)
        for name, t in res[args.a].items():
            a.setdefault(name, []).append(t)
        for name, t in res[args.b].items():
            b.setdefault(name, []).append(t)
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    print(f"{'benchmark':50} {'A median':>10} {'B median':>10} {'B/A paired':>11} {'range':>13}")
    for name in a:
        ratios = [y / x for x, y in zip(a[name], b[name])]
        print(f"{name:50} {statistics.median(a[name]):10.2f} {statistics.median(b[name]):10.2f} "
              f"{statistics.median(ratios):11.3f} {min(ratios):6.3f}-{max(ratios):.3f}")


if __name__ == "__main__":
    main()
