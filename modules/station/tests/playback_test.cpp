// Playback control: pause holds the run loop, step lets one frame through, speed paces frames by
// their timestamps, stop releases everything, live input refuses the controls.
#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "aeroptam/station/playback.hpp"

namespace aeroptam::station {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

TEST(Playback, AsFastAsPossibleNeverWaits) {
  Playback pb(0.0, false);
  const auto t0 = Clock::now();
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(pb.wait_turn(i * 1.0));  // 100 s of flight
  EXPECT_LT(seconds_since(t0), 1.0);
}

TEST(Playback, RealTimeSpeedPacesByTimestamps) {
  Playback pb(1.0, false);
  const auto t0 = Clock::now();
  ASSERT_TRUE(pb.wait_turn(10.0));  // first frame: no wait, anchors the clock
  ASSERT_TRUE(pb.wait_turn(10.3));
  EXPECT_GE(seconds_since(t0), 0.28);
  Playback fast(4.0, false);
  const auto t1 = Clock::now();
  ASSERT_TRUE(fast.wait_turn(0.0));
  ASSERT_TRUE(fast.wait_turn(0.8));  // 0.2 s at 4x
  const double dt = seconds_since(t1);
  EXPECT_GE(dt, 0.18);
  EXPECT_LT(dt, 0.7);
}

TEST(Playback, PauseHoldsUntilStepOrResume) {
  Playback pb(0.0, false);
  ASSERT_TRUE(pb.pause().ok());
  std::atomic<int> passed{0};
  std::thread loop([&] {
    for (int i = 0; i < 3; ++i) {
      if (!pb.wait_turn(i)) return;
      ++passed;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(passed.load(), 0);
  ASSERT_TRUE(pb.step().ok());
  for (int i = 0; i < 200 && passed.load() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(passed.load(), 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(passed.load(), 1);  // one step, one frame
  ASSERT_TRUE(pb.resume().ok());
  loop.join();
  EXPECT_EQ(passed.load(), 3);
}

TEST(Playback, StopReleasesAPausedLoop) {
  Playback pb(1.0, false);
  ASSERT_TRUE(pb.pause().ok());
  std::atomic<bool> result{true};
  std::thread loop([&] { result = pb.wait_turn(0.0); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  pb.stop();
  loop.join();
  EXPECT_FALSE(result.load());
}

TEST(Playback, StopReleasesAPacedWait) {
  Playback pb(1.0, false);
  ASSERT_TRUE(pb.wait_turn(0.0));
  const auto t0 = Clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    pb.stop();
  });
  EXPECT_FALSE(pb.wait_turn(60.0));  // would wait a minute
  stopper.join();
  EXPECT_LT(seconds_since(t0), 5.0);
}

TEST(Playback, RefusesBadCommands) {
  Playback pb(1.0, false);
  EXPECT_FALSE(pb.step().ok());  // not paused
  EXPECT_FALSE(pb.set_speed(-1).ok());
  EXPECT_FALSE(pb.set_speed(std::numeric_limits<double>::quiet_NaN()).ok());
  EXPECT_TRUE(pb.set_speed(2.5).ok());
  EXPECT_DOUBLE_EQ(pb.state().speed, 2.5);
  Playback live(1.0, true);
  const auto r = live.pause();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("live"), std::string::npos);
  EXPECT_TRUE(live.wait_turn(0.0));
  EXPECT_TRUE(live.wait_turn(100.0));  // live frames are never held
}

}  // namespace
}  // namespace aeroptam::station
