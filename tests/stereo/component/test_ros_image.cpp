// sensor_msgs/Image <-> cv::Mat, including the malformed messages a peer may send.
#include "ros_image.hpp"

#include <gtest/gtest.h>

namespace endoscan::stereo {
namespace {

TEST(RosImage, Bgr8RoundTripsAndRgb8IsSwapped) {
  cv::Mat image(4, 6, CV_8UC3, cv::Scalar(1, 2, 3));
  sensor_msgs::msg::Image msg;
  ASSERT_TRUE(to_image_msg(image, 42, "camera", &msg));
  EXPECT_EQ(msg.encoding(), "bgr8");
  EXPECT_EQ(msg.step(), 18U);
  cv::Mat back;
  ASSERT_TRUE(from_image_msg(msg, &back));
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  msg.encoding("rgb8");
  ASSERT_TRUE(from_image_msg(msg, &back));
  EXPECT_EQ(back.at<cv::Vec3b>(0, 0), cv::Vec3b(3, 2, 1));
}

TEST(RosImage, PaddedRowsAreRead) {
  sensor_msgs::msg::Image msg;
  msg.encoding("mono8");
  msg.width(3);
  msg.height(2);
  msg.step(4);
  msg.data({1, 2, 3, 99, 4, 5, 6, 99});
  cv::Mat back;
  ASSERT_TRUE(from_image_msg(msg, &back));
  EXPECT_EQ(back.at<std::uint8_t>(1, 2), 6);
  EXPECT_TRUE(back.isContinuous());
}

TEST(RosImage, MalformedMessagesAreErrorsNotCrashes) {
  sensor_msgs::msg::Image msg;
  msg.encoding("mono8");
  msg.width(10);
  msg.height(10);
  msg.step(10);
  msg.data(std::vector<std::uint8_t>(50));
  cv::Mat back;
  EXPECT_NE(from_image_msg(msg, &back).message().find("does not hold"), std::string::npos);
  msg.step(5);
  EXPECT_FALSE(from_image_msg(msg, &back));
  msg.encoding("yuv422");
  EXPECT_NE(from_image_msg(msg, &back).message().find("yuv422"), std::string::npos);
  msg.encoding("mono8");
  msg.width(0);
  EXPECT_FALSE(from_image_msg(msg, &back));
  EXPECT_FALSE(to_image_msg(cv::Mat(2, 2, CV_16UC1), 0, "camera", &msg));
}

}  // namespace
}  // namespace endoscan::stereo
