#include <gtest/gtest.h>

#include "aeroptam/mapping/mapper.hpp"

namespace aeroptam::mapping {
namespace {

TEST(MapperPolicy, FollowsPtamPriorities) {
  MapperWork w;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kIdle);
  w.retry_due = true;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kRetryOutliers);
  w.global_ba_due = true;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kGlobalBA);
  w.refind_due = true;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kRefindNewPoints);
  w.local_ba_due = true;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kLocalBA);
  w.keyframes_queued = 2;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kAddKeyFrame);
  w.initialise_queued = true;
  EXPECT_EQ(next_mapper_task(w), MapperTask::kInitialise);
}

TEST(MapperPolicy, EveryTaskHasAName) {
  for (auto t : {MapperTask::kIdle, MapperTask::kInitialise, MapperTask::kAddKeyFrame, MapperTask::kLocalBA,
                 MapperTask::kRefindNewPoints, MapperTask::kGlobalBA, MapperTask::kRetryOutliers}) {
    EXPECT_STRNE(to_string(t), "?");
  }
}

TEST(MapperConfig, ValidateNamesTheBadField) {
  MapperConfig c;
  EXPECT_TRUE(c.validate().ok());
  c.initial_baseline = -1;
  ASSERT_FALSE(c.validate().ok());
  EXPECT_NE(c.validate().error().message.find("initial_baseline"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::mapping
