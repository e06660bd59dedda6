// gfxcore/threads.h: worker counts and the library's thread-safety conventions.
//
// Conventions (each public header repeats what applies to its objects):
// - Every object that takes `threads` runs its work on its own oneTBB arena of that many
//   workers (0: every core, otherwise 1..kMaxThreads); results never depend on the count.
// - Objects are either immutable (Texture: any number of threads), synchronized (Scene:
//   queries run concurrently, mutations wait for them and exclude everything else;
//   Rasterizer and Renderer: calls are serialized, a second caller waits), or plain data
//   (RenderScene: not synchronized; whoever mutates one must not race its readers).
// - A conflicting call waits; none fails or tears a result because another thread is
//   inside the object.
// - Inputs given as views are read during the call that receives them. What a call
//   validates and then reads again (the rasterizer's indices) it copies first, so a caller
//   that rewrites its own array during the call gets a result computed from some mix of
//   the old and new values, or an error, but never a crash.
#pragma once

#include <gfxcore/export.h>

namespace gfxcore {

// Largest explicit worker count an object accepts (threads = 0, every core, is not capped).
inline constexpr int kMaxThreads = 1024;

}  // namespace gfxcore
