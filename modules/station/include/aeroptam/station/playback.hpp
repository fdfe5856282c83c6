#pragma once
// Playback control of recorded input for the ground station: pause, single step and speed
// (x real time, from the frames' timestamps). Shared by the run loop (one thread calls
// wait_turn before each frame) and the web server (any thread calls pause/resume/step/set_speed).
//
// Responsible for: when the next frame may be processed. Not responsible for: reading frames.
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "aeroptam/core/result.hpp"

namespace aeroptam::station {

struct PlaybackState {
  bool paused = false;
  double speed = 1.0;  ///< x real time; 0 = as fast as possible
  bool live = false;   ///< live input: the controls are refused
};

class Playback {
 public:
  using Clock = std::chrono::steady_clock;
  /// `speed` x real time (0 = as fast as possible); `live` input is never held back.
  Playback(double speed, bool live);

  /// Run loop: blocks until the frame stamped `t_s` may be processed (pause, step, pacing) or
  /// stop() was called. Returns false when stopped.
  bool wait_turn(double t_s);
  /// Any thread. Errors (as values) for live input or a bad speed.
  Result<PlaybackState> pause();
  Result<PlaybackState> resume();
  /// While paused, lets exactly one more frame through.
  Result<PlaybackState> step();
  Result<PlaybackState> set_speed(double speed);
  /// Wakes and releases wait_turn for good (end of the run, signal).
  void stop();
  PlaybackState state() const;

 private:
  Result<PlaybackState> check_recorded() const;  // call with mutex_ held
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  PlaybackState state_;
  bool stopped_ = false;
  int steps_ = 0;
  // Pacing anchor: the frame time and the wall time it was (re)started at.
  bool anchored_ = false;
  double anchor_t_ = 0.0;
  Clock::time_point anchor_wall_{};
};

}  // namespace aeroptam::station
