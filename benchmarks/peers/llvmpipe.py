"""Mesa llvmpipe, the reference software rasterizer of OpenGL, as a peer of gc.Rasterizer.

Headless EGL through moderngl (PyPI) on Debian's Mesa (libegl1 libegl-mesa0
libgl1-mesa-dri); the D32F depth buffer is made with PyOpenGL, since moderngl only offers
24-bit depth. `available()` says whether it can run here. `Llvmpipe` draws (N, 4)
clip-space positions with a 4x4 MVP into the D32F depth buffer and an R32I buffer of
triangle ids (gl_PrimitiveID + 1, so 0 is empty), to compare coverage pixel for pixel.

Orientation: OpenGL's window y points up and glReadPixels returns the bottom row first;
gfxcore's screen y points down. Drawing the y-mirrored geometry, (x, -y) in NDC, and
comparing llvmpipe's rows as read with gfxcore's rows as they are makes the two the same
picture in the same raster order, with the fill rule's ties broken the same way.
"""

from __future__ import annotations

import os

import numpy as np

VERTEX = """
#version 330
uniform mat4 mvp;
uniform float mirror;
in vec4 position;
void main() {
    vec4 c = mvp * position;
    gl_Position = vec4(c.x, mirror * c.y, c.z, c.w);
}
"""
FRAGMENT = """
#version 330
out int id;
void main() { id = gl_PrimitiveID + 1; }
"""


def available() -> bool:
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl")
        ok = "llvmpipe" in ctx.info["GL_RENDERER"]
        ctx.release()
        return ok
    except Exception:
        return False


class Llvmpipe:
    def __init__(self, width: int, height: int, threads: int | None = None):
        if threads is not None:
            # Read when the driver's screen is created: set before the first context.
            os.environ["LP_NUM_THREADS"] = str(threads)
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        import moderngl
        from OpenGL import GL

        self.ctx = moderngl.create_standalone_context(backend="egl")
        if "llvmpipe" not in self.ctx.info["GL_RENDERER"]:
            raise RuntimeError(f"not llvmpipe: {self.ctx.info['GL_RENDERER']}")
        self.width, self.height = width, height
        self.ids = self.ctx.renderbuffer((width, height), components=1, dtype="i4")
        self._depth = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self._depth)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT32F, width, height)
        self._fb = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._fb)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, self.ids.glo)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, self._depth)
        if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError("incomplete framebuffer")
        self.fbo = self.ctx.detect_framebuffer(self._fb)
        self.prog = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
        self.vao = None

    @property
    def renderer(self) -> str:
        return self.ctx.info["GL_RENDERER"]

    def load(self, positions: np.ndarray, triangles: np.ndarray, mvp: np.ndarray, mirror: bool = True) -> None:
        """Uploads a workload: positions (N, 4) float32, triangles (M, 3) uint32."""
        if self.vao is not None:
            self.vao.release()
        self.vbo = self.ctx.buffer(np.ascontiguousarray(positions, np.float32).tobytes())
        self.ibo = self.ctx.buffer(np.ascontiguousarray(triangles, np.uint32).tobytes())
        self.vao = self.ctx.vertex_array(self.prog, [(self.vbo, "4f", "position")], self.ibo, index_element_size=4)
        # GLSL mat4 is column-major: upload the row-major NumPy matrix transposed.
        self.prog["mvp"].write(np.ascontiguousarray(np.asarray(mvp, np.float64).T, np.float32).tobytes())
        self.prog["mirror"].value = -1.0 if mirror else 1.0

    def draw(self, cull: str = "none", depth_test: bool = True) -> None:
        """Clears (ids 0, depth 1) and draws the loaded workload."""
        import moderngl

        self.fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self.ctx.clear(0, 0, 0, 0, depth=1.0)
        flags = moderngl.DEPTH_TEST if depth_test else 0
        if cull != "none":
            flags |= moderngl.CULL_FACE
            # gfxcore's front faces are counter-clockwise in NDC; the y mirror flips that.
            self.ctx.front_face = "cw"
            self.ctx.cull_face = cull
        self.ctx.enable_only(flags)
        self.ctx.depth_func = "<"
        self.vao.render(moderngl.TRIANGLES)

    def finish(self) -> None:
        self.ctx.finish()

    def triangle_ids(self) -> np.ndarray:
        """(H, W) int32 triangle ids, -1 where nothing was drawn, rows as read."""
        raw = np.frombuffer(self.fbo.read(components=1, dtype="i4", attachment=0), np.int32)
        return raw.reshape(self.height, self.width) - 1
