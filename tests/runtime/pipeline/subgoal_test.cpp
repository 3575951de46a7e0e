#include "pointact/pipeline/subgoal.h"

#include <gtest/gtest.h>

namespace pointact::pipeline {
namespace {

TEST(Subgoal, SwitchesAfterClosingAndRisingMoreThanOneCentimetre) {
  SubgoalTracker t;
  t.reset(1);
  EXPECT_EQ(t.active(), Subgoal::kReachTarget);
  EXPECT_FALSE(t.update(0.08, 0.30).switched);  // open, descending
  EXPECT_FALSE(t.update(0.08, 0.10).switched);
  EXPECT_TRUE(t.update(0.025, 0.10).closed_now);  // closes on the object at z = 0.10
  EXPECT_FALSE(t.update(0.025, 0.109).switched);  // 9 mm: not yet
  EXPECT_TRUE(t.update(0.025, 0.1105).switched);
  EXPECT_EQ(t.active(), Subgoal::kTransportToPlacement);
  // Latched: opening or descending again does not switch back.
  EXPECT_FALSE(t.update(0.08, 0.05).switched);
  EXPECT_EQ(t.active(), Subgoal::kTransportToPlacement);
  t.reset(2);
  EXPECT_EQ(t.active(), Subgoal::kReachTarget);
  EXPECT_EQ(t.episode_id(), 2u);
}

TEST(Subgoal, AnEmptyGraspOrAnOpenGripperNeverSwitches) {
  SubgoalTracker t;
  t.reset(1);
  t.update(0.001, 0.10);  // fully shut: nothing in the hand
  EXPECT_FALSE(t.update(0.001, 0.20).switched);
  EXPECT_FALSE(t.update(0.08, 0.40).switched);  // open and high
  EXPECT_EQ(t.active(), Subgoal::kReachTarget);
}

TEST(Subgoal, RiseCountsFromTheLastClosing) {
  SubgoalTracker t;
  t.reset(1);
  t.update(0.02, 0.10);
  t.update(0.08, 0.20);  // regrasp: opens high up
  t.update(0.02, 0.20);  // closes again at 0.20
  EXPECT_FALSE(t.update(0.02, 0.205).switched);
  EXPECT_TRUE(t.update(0.02, 0.2111).switched);
}

}  // namespace
}  // namespace pointact::pipeline
