// ThreadPool: a oneTBB arena whose threads are pinned, one per CPU, while they work in it.
//
// On the 2-core VMs this project runs on, unpinned threads were often scheduled onto the
// same CPU (two threads ran at 0.93-1.07x of one; pinned, 1.8-2.4x: BUILD-NOTES). A
// task_scheduler_observer pins each thread to the CPU of its arena slot when it enters
// the arena and restores its previous affinity when it leaves, so a caller's thread is
// pinned only while it helps the pool. GFXCORE_PIN_THREADS=0 turns pinning off.
#pragma once

#include <gfxcore/threads.h>

#include <tbb/task_arena.h>
#include <tbb/task_scheduler_observer.h>

#include <memory>
#include <vector>

namespace gfxcore::detail {

// Returns `threads` when it is in 0..kMaxThreads; throws std::invalid_argument naming
// `who` otherwise (arenas far larger than any machine fail inside oneTBB).
int check_threads(int threads, const char* who);

class ThreadPool {
 public:
  // threads = 0: every core; otherwise 1..kMaxThreads (check_threads).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return m_threads; }

  template <class F>
  void execute(F&& f) {
    m_arena.execute(std::forward<F>(f));
  }

 private:
  class Pinner;
  int m_threads;
  tbb::task_arena m_arena;
  std::unique_ptr<Pinner> m_pinner;
};

}  // namespace gfxcore::detail
