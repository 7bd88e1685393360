#pragma once
// Step sessions: many reductions in one launch of a host backend.
//
// A Kokkos launch on a host backend forks and joins its threads, which costs microseconds (docs/performance.md,
// "Launches on host backends"), and a small sample's time step is only three reductions of a few microseconds
// of work each. A session is one launch of a team of host threads, every one of the backend's or fewer (a
// team of one runs in the calling thread, without a launch). Its first thread, the leader, runs the caller's
// code; every reduction that code reaches (reduce_items) is
// posted to the team: each thread takes its contiguous share of the work items and writes every item's value
// into the caller's partial values, the team meets at a barrier, and the leader adds the values in item
// order, as after a launch of its own. The items, their values and the order of the sums are those of a
// launch per reduction, so a session gives the same bits, whatever the size of its team.
//
// Inside a session the leader's code may post reductions and do host arithmetic, nothing else: Kokkos 3.4
// refuses a nested parallel_reduce or scan, and Kokkos 4 and later a fence (which freeing a View does). So
// code that builds a list, allocates or frees runs between sessions. An exception thrown
// in the leader's code ends the session and is rethrown by run(). Device spaces have no sessions, nor has a
// host backend whose teams cannot hold every thread, nor a run() inside another parallel region: run() then
// calls the code, whose reductions launch as usual.
#include <algorithm>
#include <atomic>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "grainstate/kernels/compat.hpp"
#include "grainstate/kernels/step_launch.hpp"

namespace gs {

template <class Space, bool Host = std::is_same<typename Space::memory_space, Kokkos::HostSpace>::value>
class StepSession {
 public:
  explicit StepSession(StepLaunch) {}
  bool active() const { return false; }
  static bool forms_teams() { return false; }
  bool runs_teams() const { return false; }
  template <class Body>
  void run(const char*, Body&& body, int = 0) {
    body();
  }
};

template <class Space>
class StepSession<Space, true> {
  using Policy = Kokkos::TeamPolicy<Space>;
  using Member = typename Policy::member_type;
  // One posted reduction: run(work, begin, end) computes the values of items [begin, end).
  struct Job {
    void (*run)(const void* work, int begin, int end) = nullptr;  // nullptr: the session ends
    const void* work = nullptr;
    int items = 0;
  };

 public:
  explicit StepSession(StepLaunch launch) : launch_(launch) {}
  StepSession(const StepSession&) = delete;
  StepSession& operator=(const StepSession&) = delete;

  // True while the leader runs a session's code: reductions are then posted to its team.
  bool active() const { return team_ > 0; }

  // Whether run() forms a team: the backend's teams can hold every host thread.
  static bool forms_teams() {
    const auto probe = [](const Member&) {};
    return Policy(1, 1).team_size_max(probe, Kokkos::ParallelForTag()) >= Space().concurrency();
  }

  // Whether run() would run a session with a team (of the size it is given), not the code in place with its
  // reductions launched each.
  bool runs_teams() const {
    return launch_ == StepLaunch::Session && !active() && forms_teams() && !in_parallel_region();
  }

  static bool in_parallel_region() {
#ifdef _OPENMP
    return omp_in_parallel() != 0;
#else
    return false;
#endif
  }

  // Runs body as the leader of a session of `threads` threads (1 .. the backend's; 0, or more than it has: all).
  // In place, its reductions launched each, when sessions are off, when a session is active already, when the
  // backend's teams cannot hold every host thread, and inside another parallel region (where Kokkos runs a
  // launch on one thread, or refuses it). A team of one is the calling thread, which runs every share.
  template <class Body>
  void run(const char* label, Body&& body, int threads = 0) {
    if (!runs_teams()) {
      body();
      return;
    }
    const int all = Space().concurrency();
    if (threads <= 0 || threads > all) threads = all;
    board_.size = threads;  // a team of one meets no one (Board::meet)
    std::exception_ptr error;
    const auto lead = [&] {  // the leader's part: body, its reductions posted to the team
      team_ = threads;
      try {
        body();
      } catch (...) {
        error = std::current_exception();
      }
      team_ = 0;
    };
    if (threads == 1) {
      lead();
      if (error) std::rethrow_exception(error);
      return;
    }
    const auto team = [&](const Member& m) {
      if (m.team_size() != threads) {  // no member may wait for a thread the team lacks
        if (m.team_rank() == 0)
          error = std::make_exception_ptr(std::logic_error("grainstate: a step session's team holds " +
                                                           std::to_string(m.team_size()) + " of " +
                                                           std::to_string(threads) + " threads"));
        return;
      }
      if (m.team_rank() != 0) return serve(m);
      lead();
      board_.job = Job{};
      board_.meet();  // releases the team from serve()
    };
    Kokkos::parallel_for(label, Policy(1, threads), team);
    Kokkos::fence();
    if (error) std::rethrow_exception(error);
  }

  // The leader posts run(begin, end) over [0, items), dealt out to the team in contiguous shares. Returns when
  // every member has run its share. run must not throw (the kernels' functors do not).
  template <class Run>
  void run_shares(int items, const Run& run) {
    board_.job = Job{&run_share<Run>, &run, items};
    board_.meet();
    share(0, team_, board_.job);
    board_.meet();
  }

 private:
  template <class Run>
  static void run_share(const void* run, int begin, int end) {
    (*static_cast<const Run*>(run))(begin, end);
  }

  // Member `rank`'s contiguous share of the job's items in a team of `size` (the same for every job of the
  // same size).
  static void share(int rank, int size, const Job& j) {
    const int per = (j.items + size - 1) / size;
    const int begin = std::min(j.items, rank * per);
    j.run(j.work, begin, std::min(j.items, begin + per));
  }

  void serve(const Member& m) {
    for (;;) {
      board_.meet();  // a job is posted
      const Job j = board_.job;
      if (j.run == nullptr) return;
      share(m.team_rank(), m.team_size(), j);
      board_.meet();  // the job is done
    }
  }

  // The team's barrier and the posted job, in one cache line: a member waiting at the barrier finds the job
  // in the line that releases it. The barrier spins, since a member waits out the leader's host work between
  // two jobs (microseconds), where Kokkos's team barrier soon backs off to sleeping and wakes late. After a
  // long wait (a thread descheduled on a busy machine) it yields the core at every turn.
  struct alignas(64) Board {
    std::atomic<int> arrived{0};
    std::atomic<unsigned> generation{0};
    int size = 1;
    Job job;
    void meet() {
      if (size == 1) return;
      const unsigned g = generation.load(std::memory_order_acquire);
      if (arrived.fetch_add(1, std::memory_order_acq_rel) == size - 1) {
        arrived.store(0, std::memory_order_relaxed);
        generation.store(g + 1, std::memory_order_release);
        return;
      }
      for (long spins = 0; generation.load(std::memory_order_acquire) == g; ++spins)
        if (spins > kSpinsBeforeYield) std::this_thread::yield();
    }
    static constexpr long kSpinsBeforeYield = 1 << 16;
  };

  StepLaunch launch_;
  int team_ = 0;  // the active session's team size (0: none active)
  Board board_;
};

}  // namespace gs
