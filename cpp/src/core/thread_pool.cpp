#include "core/thread_pool.h"

#include <pthread.h>
#include <sched.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gfxcore::detail {
namespace {

// The CPUs this process may run on, in order.
std::vector<int> allowed_cpus() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0)
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

bool pinning_enabled() {
  const char* env = std::getenv("GFXCORE_PIN_THREADS");
  return env == nullptr || std::strcmp(env, "0") != 0;
}

}  // namespace

class ThreadPool::Pinner : public tbb::task_scheduler_observer {
 public:
  Pinner(tbb::task_arena& arena, std::vector<int> cpus) : tbb::task_scheduler_observer(arena), m_cpus(std::move(cpus)) {
    observe(true);
  }
  ~Pinner() override { observe(false); }

  void on_scheduler_entry(bool) override {
    const int slot = tbb::this_task_arena::current_thread_index();
    if (slot < 0 || m_cpus.empty()) return;
    Saved& saved = saved_mask();
    saved.valid = pthread_getaffinity_np(pthread_self(), sizeof saved.set, &saved.set) == 0;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(m_cpus[std::size_t(slot) % m_cpus.size()], &one);
    pthread_setaffinity_np(pthread_self(), sizeof one, &one);
  }

  void on_scheduler_exit(bool) override {
    Saved& saved = saved_mask();
    if (saved.valid) pthread_setaffinity_np(pthread_self(), sizeof saved.set, &saved.set);
    saved.valid = false;
  }

 private:
  struct Saved {
    cpu_set_t set;
    bool valid = false;
  };
  static Saved& saved_mask() {
    thread_local Saved saved;
    return saved;
  }
  std::vector<int> m_cpus;
};

int check_threads(int threads, const char* who) {
  if (threads < 0 || threads > kMaxThreads)
    throw std::invalid_argument(std::string(who) + ": threads must be in 0.." + std::to_string(kMaxThreads) +
                                " (0: every core), got " + std::to_string(threads));
  return threads;
}

ThreadPool::ThreadPool(int threads)
    : m_threads(check_threads(threads, "ThreadPool") > 0 ? threads : tbb::this_task_arena::max_concurrency()), m_arena(m_threads) {
  std::vector<int> cpus = allowed_cpus();
  // Pin only when there is more than one thread and at least as many CPUs as threads.
  if (pinning_enabled() && m_threads > 1 && cpus.size() >= std::size_t(m_threads))
    m_pinner = std::make_unique<Pinner>(m_arena, std::move(cpus));
}

ThreadPool::~ThreadPool() = default;

}  // namespace gfxcore::detail
