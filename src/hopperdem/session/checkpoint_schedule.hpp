#pragma once
// When the runner writes its checkpoint (RunOptions::checkpoint), besides on interruption: at
// each multiple of the simulated interval (the same instants after a resume), and once the
// wall-clock interval has passed since the last one, whichever comes first.
#include <chrono>
#include <cmath>

#include "hopperdem/session/run.hpp"

namespace hopperdem {

class CheckpointSchedule {
 public:
  using Clock = std::chrono::steady_clock;

  // A schedule for a run that stands at simulated time `time`.
  CheckpointSchedule(const CheckpointPolicy& policy, double time)
      : policy_(policy),
        next_time_(policy.simulated_interval > 0
                       ? (std::floor(time / policy.simulated_interval + 1e-9) + 1) * policy.simulated_interval
                       : INFINITY),
        last_(Clock::now()) {}

  // Whether a checkpoint is due at simulated time t (the next simulated instant moves on).
  bool due(double t) {
    if (t >= next_time_) {
      while (next_time_ <= t) next_time_ += policy_.simulated_interval;
      return true;
    }
    return policy_.wall_seconds > 0 &&
           std::chrono::duration<double>(Clock::now() - last_).count() >= policy_.wall_seconds;
  }
  void written() { last_ = Clock::now(); }

 private:
  CheckpointPolicy policy_;
  double next_time_;
  Clock::time_point last_;
};

}  // namespace hopperdem
