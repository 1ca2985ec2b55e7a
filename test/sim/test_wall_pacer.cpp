// WallPacer (auv_docking/sim/wall_pacer.h): real-time pacing with clock slips, on a scripted clock.
#include <gtest/gtest.h>

#include <stdexcept>

#include "auv_docking/sim/wall_pacer.h"

namespace auv_docking {
namespace {

constexpr double kChunk = 0.002;
constexpr double kThreshold = 0.005;

TEST(WallPacer, OnTimeChunksEndAtTheOriginPlusThePacedTime) {
  WallPacer p(100.0, kThreshold);
  double now = 100.0;
  for (int k = 1; k <= 10; ++k) {
    const double target = p.beginChunk(kChunk, now);
    EXPECT_NEAR(target, 100.0 + k * kChunk, 1e-12);
    // Woken slightly late each time (scheduler jitter below the threshold): caught up, no slip.
    now = target + 0.0003;
    EXPECT_NEAR(p.wake(target - 0.001, 0.001, now), target, 1e-12);
  }
  EXPECT_TRUE(p.slips().empty());
  EXPECT_EQ(p.slipped(), 0.0);
}

TEST(WallPacer, ALagBelowTheThresholdIsCaughtUp) {
  WallPacer p(0.0, kThreshold);
  EXPECT_NEAR(p.beginChunk(kChunk, 0.0), 0.002, 1e-12);
  // The next chunk starts 4 ms late (e.g. a slow publish): its end stays where pacing puts it,
  // already past, so the caller runs it without waiting and the run catches up.
  EXPECT_NEAR(p.beginChunk(kChunk, 0.006), 0.004, 1e-12);
  EXPECT_TRUE(p.slips().empty());
}

TEST(WallPacer, AStallBeforeAChunkSlipsTheClockByTheLag) {
  WallPacer p(0.0, kThreshold);
  p.beginChunk(kChunk, 0.0);                  // ends at 2 ms
  const double target = p.beginChunk(kChunk, 0.032);  // 30 ms late: stalled while simulating
  ASSERT_EQ(p.slips().size(), 1u);
  EXPECT_NEAR(p.slips()[0].lag, 0.030, 1e-12);
  // The chunk keeps its full length after the stall, and every later chunk is shifted too.
  EXPECT_NEAR(target, 0.034, 1e-12);
  EXPECT_NEAR(p.beginChunk(kChunk, 0.034), 0.036, 1e-12);
  EXPECT_NEAR(p.slipped(), 0.030, 1e-12);
}

TEST(WallPacer, AStallWhileWaitingMovesTheEndOfTheChunkByTheOversleep) {
  WallPacer p(0.0, kThreshold);
  for (int k = 0; k < 9; ++k) p.beginChunk(kChunk, k * kChunk);
  double target = p.beginChunk(kChunk, 0.018);  // the last chunk of a 20 ms period
  EXPECT_NEAR(target, 0.020, 1e-12);
  // Asked to sleep 1 ms at 18.5 ms, woken at 43.5 ms: 24 ms more than asked. The period's end
  // moves by those 24 ms, to 44 ms (the 1 ms asked for counts as time the process had).
  target = p.wake(0.0185, 0.001, 0.0435);
  ASSERT_EQ(p.slips().size(), 1u);
  EXPECT_NEAR(p.slips()[0].lag, 0.024, 1e-12);
  EXPECT_NEAR(p.slips()[0].wall, 0.0435, 1e-12);
  EXPECT_NEAR(target, 0.044, 1e-12);
  // The next chunk does not slip a second time for the same stall.
  EXPECT_NEAR(p.beginChunk(kChunk, 0.044), 0.046, 1e-12);
  EXPECT_EQ(p.slips().size(), 1u);
}

TEST(WallPacer, AnOversleepBelowTheThresholdDoesNotSlip) {
  WallPacer p(0.0, kThreshold);
  const double target = p.beginChunk(kChunk, 0.0);
  EXPECT_NEAR(p.wake(0.0, 0.001, 0.005), target, 1e-12);  // 4 ms over the 1 ms asked
  EXPECT_TRUE(p.slips().empty());
}

TEST(WallPacer, RejectsANonPositiveThreshold) {
  EXPECT_THROW(WallPacer(0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(WallPacer(0.0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace auv_docking
