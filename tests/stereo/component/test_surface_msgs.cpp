// The surface as sensor_msgs/PointCloud2 and the cameras' camera_info as a calibration.
#include "surface_msgs.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace endoscan::stereo {
namespace {

SurfaceCloud sample_cloud() {
  SurfaceCloud cloud;
  for (int i = 0; i < 5; ++i) {
    SurfacePoint p;
    p.x = 0.01F * static_cast<float>(i);
    p.y = -0.02F;
    p.z = 0.07F;
    p.normal_x = 0.6F;
    p.normal_y = 0.0F;
    p.normal_z = -0.8F;
    p.r = 255;
    p.g = static_cast<std::uint8_t>(10 * i);
    p.b = 1;
    cloud.points.push_back(p);
  }
  return cloud;
}

TEST(SurfaceMsgs, PointCloud2HasTheRosLayoutAndRoundTrips) {
  const sensor_msgs::msg::PointCloud2 msg = to_point_cloud2(sample_cloud(), 1'500'000'000LL, "camera");
  ASSERT_EQ(msg.fields().size(), 7U);
  EXPECT_EQ(msg.fields()[6].name(), "rgb");
  EXPECT_EQ(msg.fields()[6].offset(), 24U);
  EXPECT_EQ(msg.point_step(), 28U);
  EXPECT_EQ(msg.width(), 5U);
  EXPECT_EQ(msg.height(), 1U);
  EXPECT_EQ(msg.header().stamp().sec(), 1);
  EXPECT_EQ(msg.header().stamp().nanosec(), 500'000'000U);
  std::uint32_t rgb = 0;
  std::memcpy(&rgb, msg.data().data() + std::size_t{28 * 2 + 24}, 4);
  EXPECT_EQ(rgb, 0x00FF1401U);  // PCL's packing: r << 16 | g << 8 | b
  SurfaceCloud back;
  ASSERT_TRUE(from_point_cloud2(msg, &back));
  ASSERT_EQ(back.points.size(), 5U);
  EXPECT_FLOAT_EQ(back.points[3].x, 0.03F);
  EXPECT_FLOAT_EQ(back.points[3].normal_x, 0.6F);
  EXPECT_FLOAT_EQ(back.points[3].normal_z, -0.8F);
  EXPECT_EQ(back.points[3].g, 30);
}

TEST(SurfaceMsgs, CloudsWithoutNormalsOrWithBadFieldsAreHandled) {
  sensor_msgs::msg::PointCloud2 msg = to_point_cloud2(sample_cloud(), 0, "camera");
  msg.fields().resize(3);  // x, y, z only: normals read as 0
  SurfaceCloud back;
  ASSERT_TRUE(from_point_cloud2(msg, &back));
  EXPECT_EQ(back.points[1].normal_z, 0.0F);
  msg.fields()[2].datatype(sensor_msgs::msg::PointField_Constants::FLOAT64);
  EXPECT_NE(from_point_cloud2(msg, &back).message().find("'z'"), std::string::npos);
  msg = to_point_cloud2(sample_cloud(), 0, "camera");
  msg.data().resize(10);
  EXPECT_FALSE(from_point_cloud2(msg, &back));
}

TEST(SurfaceMsgs, CameraInfoBecomesTheCalibrationItCarries) {
  sensor_msgs::msg::CameraInfo info;
  info.width(720);
  info.height(576);
  info.distortion_model("plumb_bob");
  info.d({-0.1, 0.06, 0.001, -0.0005, 0.0});
  info.k({835.2, 0, 364.8, 0, 838.6, 285.3, 0, 0, 1});
  info.r({1, 0, 0, 0, 1, 0, 0, 0, 1});
  info.p({835.2, 0, 364.8, -4.176, 0, 838.6, 285.3, 0, 0, 0, 1, 0});
  const CameraCalibration c = from_camera_info_msg(info, "right");
  EXPECT_EQ(c.width_px, 720);
  EXPECT_EQ(c.K(1, 2), 285.3);
  EXPECT_EQ(c.P(0, 3), -4.176);
  ASSERT_EQ(c.D.size(), 5U);
  EXPECT_EQ(c.D[2], 0.001);
  EXPECT_EQ(c.camera_name, "right");
}

}  // namespace
}  // namespace endoscan::stereo
