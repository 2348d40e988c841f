// The change history of a session's parameters, with the undo cursor (session.hpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gainset.hpp"
#include "session.hpp"

namespace quadlab {

// ---------------------------------------------------------------------------------------------
// Change history

namespace {
std::int64_t WallMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

void ChangeHistory::Record(const Params& before, const Params& after, double t,
                           const std::string& source, const std::string& note, bool mergeable,
                           std::chrono::steady_clock::time_point now) {
  std::vector<ParamChange::Key> keys;
  Params b = before, a = after;  // GetParam reads through the table's non-const accessors
  for (const auto& info : ParamTable()) {
    const double x = GetParam(b, info), y = GetParam(a, info);
    if (x != y) keys.push_back({info.key, x, y});
  }
  if (keys.empty()) return;
  const bool had_undone = cursor_ < ring_.size();
  ring_.erase(ring_.begin() + static_cast<std::ptrdiff_t>(cursor_), ring_.end());  // no redo
  if (mergeable && !had_undone && !ring_.empty()) {
    ParamChange& last = ring_.back();
    bool same = last.source == source && last.note == note && last.role == role_ &&
                last.keys.size() == keys.size() &&
                std::chrono::duration<double>(now - last.last).count() <= kMergeWindow;
    for (std::size_t i = 0; same && i < keys.size(); ++i) same = last.keys[i].key == keys[i].key;
    if (same) {
      for (std::size_t i = 0; i < keys.size(); ++i) last.keys[i].after = keys[i].after;
      last.last = now;
      last.t = t;
      last.wall_ms = WallMs();
      role_.clear();
      return;
    }
  }
  ParamChange c;
  c.id = next_id_++;
  c.t = t;
  c.wall_ms = WallMs();
  c.source = source;
  c.note = note;
  c.role = std::move(role_);
  role_.clear();
  c.keys = std::move(keys);
  c.last = now;
  ring_.push_back(std::move(c));
  while (ring_.size() > kCapacity) ring_.pop_front();
  cursor_ = ring_.size();
}

const ParamChange* ChangeHistory::UndoTarget() const {
  return cursor_ == 0 ? nullptr : &ring_[cursor_ - 1];
}

const ParamChange* ChangeHistory::RedoTarget() const {
  return cursor_ >= ring_.size() ? nullptr : &ring_[cursor_];
}

bool ChangeHistory::ValuesAt(std::uint64_t id, Params* p) const {
  std::size_t stop = 0;  // records [stop, cursor_) are reverted
  if (id != 0) {
    bool found = false;
    for (std::size_t i = 0; i < cursor_; ++i)
      if (ring_[i].id == id) stop = i + 1, found = true;
    if (!found) return false;
  }
  for (std::size_t i = cursor_; i-- > stop;)
    for (const auto& k : ring_[i].keys) FindParam(k.key)->ref(*p) = k.before;
  return true;
}

void ChangeHistory::Clear() {
  ring_.clear();
  cursor_ = 0;
}

ParamHistory ChangeHistory::View() const {
  ParamHistory h;
  h.capacity = kCapacity;
  h.cursor = cursor_;
  h.changes.assign(ring_.begin(), ring_.end());
  return h;
}

}  // namespace quadlab
