"""Two or more builds of libgfxcore side by side: draws alternated between them, paired.

  python benchmarks/ab_draws.py [--workload W2_ggx] [--threads 2] [--rounds 40]
                                [--server build/test/benchmarks/ab_draws] LIBDIR LIBDIR...

Each LIBDIR holds a copy of one build's libgfxcore.so* (e.g. `cp -a build/test/cpp/
libgfxcore*.so* /tmp/lib-a/`, before and after a change; the server is the one
`scripts/test.sh` builds, and LD_LIBRARY_PATH overrides its RUNPATH). One ab_draws server per LIBDIR
runs with LD_LIBRARY_PATH=LIBDIR, each keeping its workload and rasterizer warm; a round
asks every server for one draw, in turn (the order reversed every other round). Printed
per build: the least and the median draw time, the hash of its outputs (builds that
claim the same results must agree), and against the first build the median over rounds of
the round's time ratio. On a shared machine whose speed moves by tens of percent within
minutes, these paired ratios separate a few percent where separate benchmark runs do not.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("libdirs", nargs="+", type=Path)
    ap.add_argument("--workload", default="W2_ggx")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--server", type=Path, default=ROOT / "build" / "test" / "benchmarks" / "ab_draws")
    args = ap.parse_args()
    if len(args.libdirs) < 2 or args.rounds < 1:
        ap.error("give at least two library directories and at least one round")
    for d in args.libdirs:
        if not any(d.glob("libgfxcore.so*")):
            ap.error(f"{d} holds no libgfxcore.so*")
    procs = []
    for d in args.libdirs:
        env = dict(os.environ, LD_LIBRARY_PATH=str(d.resolve()))
        procs.append(subprocess.Popen([str(args.server), args.workload, str(args.threads)], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, text=True, env=env))

    def ask(p: subprocess.Popen, command: str) -> str:
        p.stdin.write(command + "\n")
        p.stdin.flush()
        return p.stdout.readline().strip()

    times: list[list[float]] = [[] for _ in procs]
    for r in range(args.rounds):
        order = range(len(procs)) if r % 2 == 0 else reversed(range(len(procs)))
        for i in order:
            times[i].append(float(ask(procs[i], "d")))
    hashes = [ask(p, "h") for p in procs]
    for p in procs:
        p.stdin.close()
        p.wait()
    width = max(len(str(d)) for d in args.libdirs)
    print(f"# {args.workload}, {args.threads} threads, {args.rounds} rounds")
    for d, t, h in zip(args.libdirs, times, hashes):
        print(f"{str(d):<{width}}  min {min(t):8.2f} ms  median {statistics.median(t):8.2f} ms  hash {h}")
    for d, t in zip(args.libdirs[1:], times[1:]):
        ratios = [b / a for a, b in zip(times[0], t)]
        print(f"{str(d)} / {args.libdirs[0]}: median paired ratio {statistics.median(ratios):.3f}"
              f" (ratio of the minima {min(t) / min(times[0]):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
