// The SSE hub of a session (session.hpp): frames and events to every open stream.
#include "session.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gainset.hpp"

namespace quadlab {

// ---------------------------------------------------------------------------------------------
// SSE hub

std::string FormatSse(std::string_view event, std::string_view data, std::uint64_t id) {
  std::string out;
  out.reserve(data.size() + event.size() + 32);
  out += "event: ";
  out += event;
  out += '\n';
  if (id != 0) {
    out += "id: ";
    out += std::to_string(id);
    out += '\n';
  }
  out += "data: ";
  out += data;  // JSON without newlines (nlohmann's compact dump)
  out += "\n\n";
  return out;
}

void SseHub::PublishFrame(std::uint64_t seq, Message sse) {
  {
    std::lock_guard lk(m_);
    frame_ = std::move(sse);
    frame_seq_ = seq;
  }
  cv_.notify_all();
}

void SseHub::PublishEvent(Message sse) {
  {
    std::lock_guard lk(m_);
    events_.emplace_back(++event_seq_, std::move(sse));
    while (events_.size() > kMaxEvents) events_.pop_front();
  }
  cv_.notify_all();
}

SseHub::Cursor SseHub::NewCursor() const {
  std::lock_guard lk(m_);
  return Cursor{0, event_seq_};
}

bool SseHub::Wait(Cursor& c, std::chrono::milliseconds timeout, std::vector<Message>& out) {
  std::unique_lock lk(m_);
  cv_.wait_for(lk, timeout, [&] {
    return closed_ || (frame_ && frame_seq_ != c.frame_seq) || event_seq_ != c.event_seq;
  });
  if (closed_) return false;
  for (const auto& [s, msg] : events_)
    if (s > c.event_seq) out.push_back(msg);
  c.event_seq = event_seq_;
  if (frame_ && frame_seq_ != c.frame_seq) {
    out.push_back(frame_);
    c.frame_seq = frame_seq_;
  }
  return true;
}

void SseHub::Close() {
  {
    std::lock_guard lk(m_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool SseHub::closed() const {
  std::lock_guard lk(m_);
  return closed_;
}

std::uint64_t SseHub::frame_seq() const {
  std::lock_guard lk(m_);
  return frame_seq_;
}

}  // namespace quadlab
