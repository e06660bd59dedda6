"""The gfxcore command: `gfxcore info`, `gfxcore demo`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import _core


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(p) for p in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 640x480; got {text!r}") from None
    if w <= 0 or h <= 0 or w > 16384 or h > 16384:
        raise argparse.ArgumentTypeError(f"width and height must be in 1..16384; got {text!r}")
    return w, h


def cmd_info(_: argparse.Namespace) -> int:
    info = _core.build_info()
    print(f"gfxcore {info['version']}")
    print(f"  ISA: active {_core.active_isa()}, supported {_core.supported_isa()}"
          f" (AVX2 kernels {'built' if info['avx2_kernels'] else 'not built'})")
    print(f"  build: {info['compiler']}, {info['build_type']}")
    embree = info["embree"]
    if embree:
        print(f"  backends: native, embree (built against {embree}, runtime {_core.embree_runtime_version()})")
    else:
        print("  backends: native")
    for key in ("tbb", "glm", "openimageio", "tinygltf"):
        print(f"  {key}: {info[key]}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from . import _demo

    width, height = args.size
    stats = _demo.run(args.output, width, height, args.threads)
    print(f"wrote {args.output} ({width}x{height}): Spot, {int(stats['triangles'])} triangles rasterized "
          f"in {stats['draw_seconds'] * 1e3:.2f} ms ({stats['triangles_per_second'] / 1e6:.1f} M triangles/s, "
          f"{int(stats['fragments'])} fragments, ISA {_core.active_isa()}), shaded in {stats['shade_seconds'] * 1e3:.2f} ms; "
          f"{100 * stats['coverage']:.1f}% of pixels covered")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="gfxcore", description="gfxcore command line")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="print the build: version, ISA, backends, dependency versions")
    demo = sub.add_parser("demo", help="rasterize and shade the bundled, textured Spot mesh (an image file)")
    demo.add_argument("-o", "--output", type=Path, default=Path("gfxcore-demo.png"))
    demo.add_argument("--size", type=_size, default=(640, 480), help="WIDTHxHEIGHT (default 640x480)")
    demo.add_argument("--threads", type=int, default=0, help="rasterizer threads (default 0: every core)")
    args = parser.parse_args(argv)
    if args.command == "demo" and args.threads < 0:
        parser.error("--threads must be >= 0")
    return {"info": cmd_info, "demo": cmd_demo}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
