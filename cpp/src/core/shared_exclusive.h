// SharedExclusive: a lock for objects whose queries may run together and whose mutations
// need them alone (lock_shared / lock, for std::shared_lock / std::unique_lock). A waiting
// writer holds off new readers: with std::shared_mutex (glibc prefers readers) a stream of
// overlapping queries from a few threads would keep a commit waiting forever.
#pragma once

#include <condition_variable>
#include <mutex>

namespace gfxcore::detail {

class SharedExclusive {
 public:
  void lock_shared() {
    std::unique_lock<std::mutex> l(m_mutex);
    m_changed.wait(l, [&] { return !m_writer && m_writers_waiting == 0; });
    ++m_readers;
  }
  void unlock_shared() {
    std::lock_guard<std::mutex> l(m_mutex);
    if (--m_readers == 0) m_changed.notify_all();
  }
  void lock() {
    std::unique_lock<std::mutex> l(m_mutex);
    ++m_writers_waiting;
    m_changed.wait(l, [&] { return !m_writer && m_readers == 0; });
    --m_writers_waiting;
    m_writer = true;
  }
  void unlock() {
    std::lock_guard<std::mutex> l(m_mutex);
    m_writer = false;
    m_changed.notify_all();
  }

 private:
  std::mutex m_mutex;
  std::condition_variable m_changed;
  int m_readers = 0, m_writers_waiting = 0;
  bool m_writer = false;
};

}  // namespace gfxcore::detail
