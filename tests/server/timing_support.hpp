// Wall-clock helpers for the server tests whose property involves time (docs/testing.md lists
// every such threshold). A loaded 2-core machine delays every thread, the server's as much as
// the test's, so a threshold is either generous (a deadline, not a speed), measured over a long
// enough window, a ratio of two things measured over the same window, or scaled by what a plain
// sleeping thread achieved meanwhile (LoadMeter).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace quadlab::testtime {

using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// Seconds from `t0` to now.
inline double Since(Clock::time_point t0) { return Seconds(Clock::now() - t0); }

/// Waits until `pred` holds or `seconds` pass; returns pred().
inline bool WaitFor(const std::function<bool()>& pred, double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  while (!pred() && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return pred();
}

/// A thread that ticks at `hz` with sleep_until, as the server's session and stream threads
/// do, and records what it achieved: its tick rate and its longest gap. What the machine's load
/// does to it, it does to the server's threads too: a frame-rate bound scaled by rate_fraction()
/// and a gap bound widened by max_gap() keep their meaning on an idle machine and hold on a
/// loaded one.
class LoadMeter {
 public:
  explicit LoadMeter(double hz = 60) : period_(1.0 / hz) {
    thread_ = std::thread([this] {
      const auto step =
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_));
      auto next = Clock::now() + step;
      auto last = Clock::now();
      std::unique_lock lk(m_);
      t0_ = last;
      while (!stop_) {
        cv_.wait_until(lk, next, [this] { return stop_; });
        const auto now = Clock::now();
        ++ticks_;
        max_gap_ = std::max(max_gap_, Seconds(now - last));
        last = now;
        t1_ = now;
        next += step;
        if (next <= now) next = now + step;  // missed ticks are skipped, as the server does
      }
    });
  }
  ~LoadMeter() { Stop(); }
  void Stop() {
    {
      std::lock_guard lk(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  /// Achieved ticks / nominal ticks over its life so far (1 on an idle machine).
  double rate_fraction() const {
    std::lock_guard lk(m_);
    const double span = Seconds(t1_ - t0_);
    return span > 0 ? std::min(1.0, static_cast<double>(ticks_) * period_ / span) : 1.0;
  }
  /// Longest time between two of its ticks (one period on an idle machine).
  double max_gap() const {
    std::lock_guard lk(m_);
    return max_gap_;
  }

 private:
  const double period_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  bool stop_{false};
  long ticks_{0};
  double max_gap_{0};
  Clock::time_point t0_{}, t1_{};
  std::thread thread_;
};

/// How long it takes, right now, to wake `n` threads blocked on a condition variable and join
/// them: the scheduling part of stopping n stream threads. A shutdown bound of "1 s" becomes
/// 1 s + 3x this (a few ms on an idle machine).
inline double WakeAndJoinSeconds(int n) {
  std::mutex m;
  std::condition_variable cv;
  bool go = false;
  std::atomic<int> waiting{0};
  std::vector<std::thread> ts;
  for (int i = 0; i < n; ++i)
    ts.emplace_back([&] {
      std::unique_lock lk(m);
      ++waiting;
      cv.wait(lk, [&] { return go; });
    });
  while (waiting.load() < n) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto t0 = Clock::now();
  {
    std::lock_guard lk(m);
    go = true;
  }
  cv.notify_all();
  for (auto& t : ts) t.join();
  return Seconds(Clock::now() - t0);
}

}  // namespace quadlab::testtime
