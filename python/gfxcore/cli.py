"""The gfxcore command: `gfxcore render`, `gfxcore info`, `gfxcore demo`."""

from __future__ import annotations

import argparse
import os
import sys
import time
import typing
from pathlib import Path

from . import _core


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(p) for p in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 640x480; got {text!r}") from None
    limit = _core.MAX_FRAMEBUFFER_SIZE
    if w <= 0 or h <= 0 or w > limit or h > limit:
        raise argparse.ArgumentTypeError(f"width and height must be in 1..{limit}; got {text!r}")
    return w, h


def _glue_negative_sizes(argv: list[str]) -> list[str]:
    """`--size -5x10` as `--size=-5x10`: argparse takes a value that starts with '-' (and is
    not a plain negative number) for an option and would report a missing value instead of
    the bad size."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] == "--size" and arg[:1] == "-" and arg[1:2].isdigit():
            out[-1] = f"--size={arg}"
        else:
            out.append(arg)
    return out


def _quantity(value: float, unit: str) -> str:
    """A figure with three significant digits and a k, M or G prefix, so that small and
    large ones both read: '12 triangles/s', '12.3 k triangles/s', '4.56 M rays/s'."""
    for prefix, scale in (("G ", 1e9), ("M ", 1e6), ("k ", 1e3)):
        if abs(value) >= 0.9995 * scale:  # what .3g rounds up to 1000 of the unit below
            return f"{value / scale:.3g} {prefix}{unit}"
    return f"{value:.3g} {unit}"


def _ms(seconds: float) -> str:
    """A time in milliseconds, three significant digits below 100 ms: '0.0421 ms', '12.5 ms'."""
    ms = seconds * 1e3
    return f"{ms:.0f} ms" if ms >= 99.95 else f"{ms:.3g} ms"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _color(text: str) -> tuple[float, float, float]:
    try:
        r, g, b = (float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected R,G,B, e.g. 0.3,0.35,0.4; got {text!r}") from None
    if min(r, g, b) < 0:
        raise argparse.ArgumentTypeError(f"color components must be >= 0; got {text!r}")
    return r, g, b


def cmd_info(_: argparse.Namespace) -> int:
    info = _core.build_info()
    print(f"gfxcore {info['version']}")
    print(f"  ISA: active {_core.active_isa()}, supported {_core.supported_isa()}"
          f" (AVX2 kernels {'built' if info['avx2_kernels'] else 'not built'},"
          f" AVX-512 kernels {'built' if info['avx512_kernels'] else 'not built'})")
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
    from . import _demo, check_image_output

    width, height = args.size
    try:
        check_image_output(args.output)  # before the work, not after
        stats = _demo.run(args.output, width, height, args.threads)
    except OSError as e:
        print(f"gfxcore demo: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.output} ({width}x{height}): Spot, {_count(int(stats['triangles']), 'triangle')} rasterized "
          f"in {_ms(stats['draw_seconds'])} ({_quantity(stats['triangles_per_second'], 'triangles/s')}, "
          f"{_count(int(stats['fragments']), 'fragment')}, ISA {_core.active_isa()}), "
          f"shaded in {_ms(stats['shade_seconds'])}; "
          f"{100 * stats['coverage']:.1f}% of pixels covered")
    return 0


class Progress:
    """A progress bar on stderr that appears only once a render has taken a moment."""

    def __init__(self, label: str, delay: float = 0.5, stream: typing.TextIO | None = None) -> None:
        self.label, self.delay, self.stream = label, delay, stream or sys.stderr
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        elapsed = time.perf_counter() - self.start
        if not self.shown and (elapsed < self.delay or fraction >= 1.0):
            return
        self.shown = True
        width = 30
        filled = int(round(width * min(max(fraction, 0.0), 1.0)))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% {elapsed:6.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def cmd_render(args: argparse.Namespace) -> int:
    from . import _render, _scenes, check_image_output, load_gltf, write_image

    width, height = args.size
    try:  # before the scene is loaded and rendered, not after
        check_image_output(args.output)
    except OSError as e:
        print(f"gfxcore render: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    background = args.background
    camera: _core.Camera | None = None
    if args.scene is None:
        scene, camera = _scenes.default_scene()
        name = "the default scene"
        if background is None:
            background = _scenes.BACKGROUND
    else:
        try:
            scene = load_gltf(args.scene)
        except (OSError, ValueError) as e:
            print(f"gfxcore render: {e}", file=sys.stderr)
            return 2
        name = str(args.scene)
    if args.camera is not None or camera is None:
        try:
            camera = _render.resolve_camera(scene, args.camera)
        except IndexError as e:
            print(f"gfxcore render: {e}", file=sys.stderr)
            return 2
    if args.scene is not None and not scene.lights:  # glTF files often carry none: a key and a fill light
        add_camera_lights(scene, camera)
    t_load = time.perf_counter() - t0
    if background is None:
        background = (0.02, 0.02, 0.025)
    try:
        renderer = _core.Renderer(scene, backend=args.backend, threads=args.threads)
    except ValueError as e:  # the scene's own problems, e.g. nothing to draw
        print(f"gfxcore render: {name}: {e}", file=sys.stderr)
        return 2
    progress = Progress(f"{args.mode} {width}x{height}")
    try:
        frame = renderer.render(camera, width=width, height=height, mode=args.mode, max_depth=args.max_depth,
                                exposure=args.exposure, background=background, supersample=args.supersample,
                                progress=progress)
        progress.close()
        write_image(args.output, frame.color)
    except (OSError, ValueError) as e:
        progress.close()
        print(f"gfxcore render: {e}", file=sys.stderr)
        return 2
    st = frame.stats
    tris = renderer.triangle_count
    samples = f", {args.supersample}x{args.supersample} samples per pixel" if args.supersample > 1 else ""
    print(f"wrote {args.output} ({width}x{height}{samples}, {args.mode}, {renderer.backend} backend, "
          f"{renderer.threads} threads): {name}")
    print(f"  scene: {_count(tris, 'triangle')} in {_count(len(scene.instances), 'instance')}, "
          f"loaded in {_ms(t_load)}, "
          f"acceleration structure built in {_ms(renderer.build_seconds)} "
          f"({_quantity(tris / max(renderer.build_seconds, 1e-9), 'triangles/s')})")
    line = f"  frame: {_ms(st['seconds'])}"
    if st["raster_seconds"] > 0:
        line += (f"; rasterized {_count(st['triangles_drawn'], 'triangle')} in {_ms(st['raster_seconds'])} "
                 f"({_quantity(st['triangles_drawn'] / st['raster_seconds'], 'triangles/s')})")
    if st["rays"] > 0:
        line += (f"; {_quantity(st['rays'], 'rays')} ({st['primary_rays']} primary, {st['shadow_rays']} shadow, "
                 f"{st['secondary_rays']} secondary) traced in {_ms(st['trace_seconds'])} "
                 f"({_quantity(st['rays'] / max(st['trace_seconds'], 1e-9), 'rays/s')})")
    print(line)
    return 0


def add_camera_lights(scene: _core.RenderScene, camera: _core.Camera) -> None:
    """Lights for a scene that has none, placed from the camera: a warm point light above
    and to the right of it, bright enough for an irradiance of about 3 at the scene's
    center, and a cool directional fill from the left."""
    import numpy as np

    m = np.asarray(camera.camera_to_world)
    right, up, back, eye = m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3]
    lo, hi = scene.bounds()
    if not np.all(lo <= hi):  # no geometry, nothing to light: the Renderer reports the empty scene
        return
    center = 0.5 * (lo + hi).astype(np.float64)
    dist = float(np.linalg.norm(center - eye)) or 1.0
    key = eye + dist * (0.6 * right + 0.8 * up + 0.2 * back)
    scene.add_light("point", position=key, color=(1.0, 0.95, 0.9),
                    intensity=3.0 * float(np.sum((key - center) ** 2)), name="key")
    fill = -back + 0.7 * right - 0.3 * up  # travels from the camera's left toward the scene
    scene.add_light("directional", direction=fill, color=(0.8, 0.85, 1.0), intensity=0.8, name="fill")


def main(argv: list[str] | None = None) -> int:
    """The command; returns its exit status. Output cut short by a closed pipe
    (`gfxcore info | head -1`) ends it quietly with 141, as SIGPIPE's default action would."""
    try:
        try:
            status = _run(sys.argv[1:] if argv is None else argv)
        except SystemExit as e:  # argparse's --help and usage errors: their output is flushed below too
            status = e.code if isinstance(e.code, int) else 2
        sys.stdout.flush()  # here, where a closed pipe is caught, not at interpreter exit
    except BrokenPipeError:
        # Python flushes stdout again at exit; pointing it at /dev/null keeps that quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + 13
    return status


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="gfxcore", description="gfxcore command line")
    sub = parser.add_subparsers(dest="command", required=True)
    render = sub.add_parser("render", help="render a glTF file, or the bundled default scene, to an image file")
    render.add_argument("scene", nargs="?", type=Path, default=None,
                        help="a .gltf or .glb file (default: the bundled scene)")
    render.add_argument("-o", "--output", type=Path, default=Path("gfxcore-render.png"),
                        help="image file (PNG, JPEG, EXR, ...; default gfxcore-render.png)")
    render.add_argument("--mode", choices=("raster", "raytrace", "hybrid"), default="hybrid",
                        help="raster (visibility buffer and shading pass, no rays), raytrace (Whitted: "
                        "shadows, reflection, refraction) or hybrid (rasterized primary visibility, the rest "
                        "ray traced); default %(default)s")
    render.add_argument("--size", type=_size, default=(1280, 720),
                        help=f"WIDTHxHEIGHT, each at most {_core.MAX_FRAMEBUFFER_SIZE} / S, S the supersampling "
                        "(default 1280x720)")
    render.add_argument("--threads", type=int, default=0, help="worker threads (default 0: every core)")
    render.add_argument("--backend", choices=("native", "embree"), default="native",
                        help="ray tracing backend (default native)")
    render.add_argument("--camera", type=int, default=None, help="index of the file's camera (default: its first, "
                        "else one framing the scene)")
    render.add_argument("--max-depth", type=int, default=6, help="reflection/refraction bounces (default 6)")
    render.add_argument("--exposure", type=float, default=0.0, help="exposure in EV (default 0)")
    render.add_argument("--supersample", type=int, default=1, choices=(1, 2, 3, 4),
                        help="S: S x S samples per pixel, averaged (anti-aliasing; default 1)")
    render.add_argument("--background", type=_color, default=None,
                        help="linear R,G,B radiance where rays leave the scene (default: the scene's sky, or 0.02,0.02,0.025)")
    sub.add_parser("info", help="print the build: version, ISA, backends, dependency versions")
    demo = sub.add_parser("demo", help="rasterize and shade the bundled, textured Spot mesh (an image file)")
    demo.add_argument("-o", "--output", type=Path, default=Path("gfxcore-demo.png"))
    demo.add_argument("--size", type=_size, default=(640, 480),
                      help=f"WIDTHxHEIGHT, each at most {_core.MAX_FRAMEBUFFER_SIZE} (default 640x480)")
    demo.add_argument("--threads", type=int, default=0, help="rasterizer threads (default 0: every core)")
    args, unknown = parser.parse_known_args(_glue_negative_sizes(argv))
    command = {"render": render, "demo": demo}.get(args.command, parser)
    if unknown:  # with the usage of the subcommand they were given to
        command.error(f"unrecognized arguments: {' '.join(unknown)}")
    if args.command in ("demo", "render") and args.threads < 0:
        command.error("--threads must be >= 0")
    if args.command == "render" and max(args.size) * args.supersample > _core.MAX_FRAMEBUFFER_SIZE:
        command.error(f"--size {args.size[0]}x{args.size[1]} with --supersample {args.supersample}: the frame of "
                      f"samples must be at most {_core.MAX_FRAMEBUFFER_SIZE} on a side")
    if args.command == "render" and args.backend == "embree" and not _core.build_info()["embree"]:
        command.error("--backend embree: this build of gfxcore has no Embree backend")
    return {"info": cmd_info, "demo": cmd_demo, "render": cmd_render}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
