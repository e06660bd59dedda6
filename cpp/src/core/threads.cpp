#include <gfxcore/threads.h>

#include <string>

namespace gfxcore {

CancelToken::CancelToken(Poll poll) : m_poll(std::move(poll)) {}

bool CancelToken::cancelled() const {
  if (m_cancelled.load(std::memory_order_relaxed)) return true;
  if (!m_poll || std::this_thread::get_id() != m_owner) return false;
  const auto now = std::chrono::steady_clock::now();
  if (now < m_next_poll) return false;
  m_next_poll = now + kPollInterval;
  if (m_poll()) m_cancelled.store(true, std::memory_order_relaxed);
  return m_cancelled.load(std::memory_order_relaxed);
}

void CancelToken::check(const char* what) const {
  if (cancelled()) throw Cancelled(std::string(what) + ": cancelled");
}

}  // namespace gfxcore
