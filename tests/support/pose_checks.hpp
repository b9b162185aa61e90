#pragma once
/// @file pose_checks.hpp
/// Test support: field-by-field equality of ROS messages, with a readable failure per field.

#include <endoscan/msgs.hpp>
#include <gtest/gtest.h>

namespace endoscan::test {

/// Every field of a PoseStamped, compared exactly (CDR carries IEEE-754 bits unchanged).
inline void expect_same_pose(const geometry_msgs::msg::PoseStamped& got,
                             const geometry_msgs::msg::PoseStamped& want) {
  EXPECT_EQ(got.header().stamp().sec(), want.header().stamp().sec());
  EXPECT_EQ(got.header().stamp().nanosec(), want.header().stamp().nanosec());
  EXPECT_EQ(got.header().frame_id(), want.header().frame_id());
  EXPECT_EQ(got.pose().position().x(), want.pose().position().x());
  EXPECT_EQ(got.pose().position().y(), want.pose().position().y());
  EXPECT_EQ(got.pose().position().z(), want.pose().position().z());
  EXPECT_EQ(got.pose().orientation().x(), want.pose().orientation().x());
  EXPECT_EQ(got.pose().orientation().y(), want.pose().orientation().y());
  EXPECT_EQ(got.pose().orientation().z(), want.pose().orientation().z());
  EXPECT_EQ(got.pose().orientation().w(), want.pose().orientation().w());
}

}  // namespace endoscan::test
