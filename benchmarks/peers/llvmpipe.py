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


# Timing: a constant color into RGBA8 (gl_PrimitiveID into an integer buffer, used for the
# coverage check, takes llvmpipe off its fast path and would flatter gfxcore's ratios).
PLAIN_FRAGMENT = """
#version 330
out vec4 frag;
void main() { frag = vec4(1.0); }
"""

# W2 shaded: the same vertex transform, plus the normal and position (object space =
# world space for the icosphere) to the fragment shader, which writes RGBA8.
SHADED_VERTEX = """
#version 330
uniform mat4 mvp;
uniform float mirror;
in vec4 position;
out vec3 v_normal;
out vec3 v_pos;
void main() {
    vec4 c = mvp * position;
    gl_Position = vec4(c.x, mirror * c.y, c.z, c.w);
    v_normal = position.xyz;
    v_pos = position.xyz;
}
"""
LAMBERT_FRAGMENT = """
#version 330
in vec3 v_normal;
in vec3 v_pos;
out vec4 frag;
uniform vec3 light_dir;
uniform vec3 base;
void main() {
    vec3 n = normalize(v_normal);
    float ndl = max(dot(n, -normalize(light_dir)), 0.0);
    vec3 c = base / 3.14159265 * ndl;
    c = c / (c + vec3(1.0));
    frag = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}
"""
# The seed's Cook-Torrance fragment shader (one point light), as in the seed text.
GGX_FRAGMENT = """
#version 330
in vec3 v_normal;
in vec3 v_pos;
out vec4 frag;
uniform vec3 uCamPos;
uniform vec3 uLightPos;
uniform vec3 uLightColor;
uniform vec3 uAlbedo;
uniform float uMetalness;
uniform float uRoughness;
const float PI = 3.14159265359;
float D_GGX(float NdH, float rough) { float a = rough * rough; float a2 = a * a; float d = NdH * NdH * (a2 - 1.0) + 1.0; return a2 / (PI * d * d); }
float G_SchlickGGX(float NdX, float rough) { float k = (rough + 1.0) * (rough + 1.0) / 8.0; return NdX / (NdX * (1.0 - k) + k); }
vec3 fresnelSchlick(float c, vec3 F0) { return F0 + (1.0 - F0) * pow(1.0 - c, 5.0); }
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(uCamPos - v_pos);
    vec3 L = normalize(uLightPos - v_pos);
    vec3 H = normalize(V + L);
    float NdV = max(dot(N, V), 1e-4);
    float NdL = max(dot(N, L), 0.0);
    float NdH = max(dot(N, H), 0.0);
    float VdH = max(dot(V, H), 0.0);
    vec3 F0 = mix(vec3(0.04), uAlbedo, uMetalness);
    float D = D_GGX(NdH, uRoughness);
    float G = G_SchlickGGX(NdV, uRoughness) * G_SchlickGGX(NdL, uRoughness);
    vec3 F = fresnelSchlick(VdH, F0);
    vec3 specular = (D * G) * F / max(4.0 * NdV * NdL, 1e-4);
    vec3 kd = (vec3(1.0) - F) * (1.0 - uMetalness);
    vec3 color = (kd * uAlbedo / PI + specular) * uLightColor * NdL;
    color = color / (color + vec3(1.0));
    frag = vec4(pow(color, vec3(1.0 / 2.2)), 1.0);
}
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
    def __init__(self, width: int, height: int):
        # The thread count is LP_NUM_THREADS as the process started with it: Mesa reads it
        # once, when the first context creates the driver's screen.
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

    def shaded_program(self, kind: str):
        """A program drawing W2 shaded: 'lambert' or 'ggx' (the seed's shader)."""
        from OpenGL import GL

        if not hasattr(self, "_color"):
            self._color = self.ctx.renderbuffer((self.width, self.height), components=4)
            self._cfb = GL.glGenFramebuffers(1)
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._cfb)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, self._color.glo)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, self._depth)
            self.color_fbo = self.ctx.detect_framebuffer(self._cfb)
        if kind == "plain":
            return self.ctx.program(vertex_shader=VERTEX, fragment_shader=PLAIN_FRAGMENT)
        frag = LAMBERT_FRAGMENT if kind == "lambert" else GGX_FRAGMENT
        return self.ctx.program(vertex_shader=SHADED_VERTEX, fragment_shader=frag)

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
