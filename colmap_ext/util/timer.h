#pragma once
// Wall-clock timing of a stage (COLMAP's src/colmap/util/timer.h role).
#include <chrono>

namespace deepaat {

class Timer {
 public:
  Timer() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

// Adds the scope's wall time to *total when it ends (a stage's time in the
// run report, however it leaves).
class ScopedTimer {
 public:
  explicit ScopedTimer(double* total) : total_(total) {}
  ~ScopedTimer() { *total_ += timer_.ElapsedSeconds(); }
  double ElapsedSeconds() const { return timer_.ElapsedSeconds(); }

 private:
  double* total_;
  Timer timer_;
};

}  // namespace deepaat
