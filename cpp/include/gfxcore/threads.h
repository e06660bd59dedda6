// gfxcore/threads.h: worker counts, cancellation of long calls, and the library's
// thread-safety conventions.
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
// - Long calls (Scene::intersect / occluded, Rasterizer::draw, Renderer::render) take an
//   optional CancelToken, check it between chunks of work, and throw Cancelled when it is
//   cancelled; the object stays consistent and usable.
#pragma once

#include <gfxcore/export.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <stdexcept>
#include <thread>

namespace gfxcore {

// Largest explicit worker count an object accepts (threads = 0, every core, is not capped).
inline constexpr int kMaxThreads = 1024;

// Thrown by a call whose CancelToken was cancelled; what() names the call.
class GFXCORE_API Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Cooperative cancellation: cancel() from any thread, or a poll function asked on the
// thread that made the token (the thread that makes the call, which also works in it)
// whether to cancel. A long call checks the token between chunks of work (a few thousand
// rays, a tile, a band of pixels), so it stops soon after the cancel.
class GFXCORE_API CancelToken {
 public:
  using Poll = std::function<bool()>;
  // The poll runs at most once per kPollInterval, so that it may take a lock (the Python
  // binding's takes the GIL to check for KeyboardInterrupt).
  static constexpr std::chrono::milliseconds kPollInterval{10};

  CancelToken() = default;
  explicit CancelToken(Poll poll);
  CancelToken(const CancelToken&) = delete;
  CancelToken& operator=(const CancelToken&) = delete;

  void cancel() noexcept { m_cancelled.store(true, std::memory_order_relaxed); }
  // Whether the call should stop: an atomic load, and on the owning thread a clock read and
  // now and then the poll. Any thread.
  bool cancelled() const;
  // Throws Cancelled("<what>: cancelled") when cancelled().
  void check(const char* what) const;

 private:
  Poll m_poll;
  std::thread::id m_owner = std::this_thread::get_id();
  mutable std::chrono::steady_clock::time_point m_next_poll{};  // the owner's only
  mutable std::atomic<bool> m_cancelled{false};
};

// Throws Cancelled when `token` is given and cancelled.
inline void check_cancel(const CancelToken* token, const char* what) {
  if (token != nullptr) token->check(what);
}

}  // namespace gfxcore
