#include "aeroptam/station/playback.hpp"

#include <cmath>

namespace aeroptam::station {

Playback::Playback(double speed, bool live) {
  state_.speed = std::isfinite(speed) && speed >= 0 ? speed : 1.0;
  state_.live = live;
}

bool Playback::wait_turn(double t_s) {
  std::unique_lock lock(mutex_);
  if (state_.live) return !stopped_;
  auto anchor_here = [&] {
    anchored_ = true;
    anchor_t_ = t_s;
    anchor_wall_ = Clock::now();
  };
  while (true) {
    // Paused: wait for resume, a step or stop. A step goes through unpaced.
    cv_.wait(lock, [&] { return stopped_ || !state_.paused || steps_ > 0; });
    if (stopped_) return false;
    if (state_.paused) {
      --steps_;
      anchored_ = false;
      return true;
    }
    if (state_.speed <= 0) {
      anchored_ = false;
      return true;
    }
    // Pacing restarts at this frame after a resume, a speed change or a time going backwards.
    if (!anchored_ || t_s < anchor_t_) {
      anchor_here();
      return true;
    }
    const auto due = anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>((t_s - anchor_t_) / state_.speed));
    // Woken early by stop, pause or a speed change (which clears the anchor): decide again.
    if (!cv_.wait_until(lock, due, [&] { return stopped_ || state_.paused || !anchored_; })) return true;
  }
}

Result<PlaybackState> Playback::check_recorded() const {
  if (state_.live) return make_error("", "playback control", "the input is a live camera; pause, step and speed apply to recordings only");
  return state_;
}

Result<PlaybackState> Playback::pause() {
  std::lock_guard lock(mutex_);
  if (auto c = check_recorded(); !c) return c;
  state_.paused = true;
  steps_ = 0;
  cv_.notify_all();
  return state_;
}

Result<PlaybackState> Playback::resume() {
  std::lock_guard lock(mutex_);
  if (auto c = check_recorded(); !c) return c;
  state_.paused = false;
  anchored_ = false;
  cv_.notify_all();
  return state_;
}

Result<PlaybackState> Playback::step() {
  std::lock_guard lock(mutex_);
  if (auto c = check_recorded(); !c) return c;
  if (!state_.paused) return make_error("", "playback control", "step needs a paused playback (pause first)");
  ++steps_;
  cv_.notify_all();
  return state_;
}

Result<PlaybackState> Playback::set_speed(double speed) {
  std::lock_guard lock(mutex_);
  if (auto c = check_recorded(); !c) return c;
  if (!std::isfinite(speed) || speed < 0 || speed > 100)
    return make_error("", "playback control", "speed must be a number in [0, 100] (x real time, 0 = as fast as possible)");
  state_.speed = speed;
  anchored_ = false;
  cv_.notify_all();
  return state_;
}

void Playback::stop() {
  std::lock_guard lock(mutex_);
  stopped_ = true;
  cv_.notify_all();
}

PlaybackState Playback::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

}  // namespace aeroptam::station
