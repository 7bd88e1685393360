#pragma once
// How many host threads run the next step session, when the engine picks the fastest (StepThreads::Fastest).
//
// A session's team may have any size from one thread to all of the backend's, and every size gives the same
// bits (host_team.hpp), so the team size is free to follow the measured speed. Which size is fastest changes
// with the sample (a small one gains little from a second core), with the phase of a run (a gas, a dense
// packing) and with the machine's other work (a thread that shares its core with another process waits for
// it at every reduction). The choice: stay on one size, measure the time per step of its last kProbe
// advances, then probe a neighbouring size (half or twice as many threads, the two in turn) for kProbe
// advances. A probe faster by kMargin is the new size; else the next probe waits twice as long (up to
// kLongestStay advances), so that a size that stays slower costs a few per cent of the run.
// Pure logic on host scalars: the caller times each advance and records it.
#include <cstdint>

namespace gs {

class ThreadChoice {
 public:
  static constexpr int kProbe = 4;           // advances timed per size and comparison
  static constexpr int kShortestStay = 16;   // advances on a size before its first probe
  static constexpr int kLongestStay = 1024;  // the longest wait between probes
  static constexpr double kMargin = 0.05;    // a probe must be this much faster per step to win

  // Sizes 1 .. all; the first is `all`.
  explicit ThreadChoice(int all) : all_(all < 1 ? 1 : all), current_(all_), stay_(kShortestStay) {}

  // The team size of the next advance.
  int threads() const { return probing_ ? probe_ : current_; }

  // An advance of `steps` steps took `seconds` on threads().
  void record(double seconds, std::int64_t steps) {
    if (steps <= 0) return;
    if (probing_) return record_probe(seconds, steps);
    ++stayed_;
    // the last kProbe advances of the stay: what a probe is compared with
    if (stayed_ > stay_ - kProbe) {
      stay_seconds_ += seconds;
      stay_steps_ += steps;
    }
    if (stayed_ >= stay_ && all_ > 1) start_probe();
  }

 private:
  void start_probe() {
    // a neighbour of the current size: half as many threads and twice as many, in turn (clamped to 1 .. all)
    const int down = current_ / 2 > 1 ? current_ / 2 : 1;
    const int up = current_ * 2 < all_ ? current_ * 2 : all_;
    probe_ = (probes_++ % 2 == 0 && down != current_) || up == current_ ? down : up;
    probing_ = true;
    probe_seconds_ = 0;
    probe_steps_ = 0;
    probed_ = 0;
  }

  void record_probe(double seconds, std::int64_t steps) {
    probe_seconds_ += seconds;
    probe_steps_ += steps;
    if (++probed_ < kProbe) return;
    const double stay_rate = stay_seconds_ / static_cast<double>(stay_steps_);
    const double probe_rate = probe_seconds_ / static_cast<double>(probe_steps_);
    if (probe_rate < (1.0 - kMargin) * stay_rate) {
      current_ = probe_;
      stay_ = kShortestStay;
    } else {
      stay_ = 2 * stay_ < kLongestStay ? 2 * stay_ : kLongestStay;
    }
    probing_ = false;
    stayed_ = 0;
    stay_seconds_ = 0;
    stay_steps_ = 0;
  }

  int all_;
  int current_;
  int stay_;            // advances of the current stay
  int stayed_ = 0;      // advances so far in it
  double stay_seconds_ = 0;
  std::int64_t stay_steps_ = 0;
  bool probing_ = false;
  int probe_ = 1;
  int probed_ = 0;
  int probes_ = 0;
  double probe_seconds_ = 0;
  std::int64_t probe_steps_ = 0;
};

}  // namespace gs
