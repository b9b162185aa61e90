// Tests for names: ROS 2 topic and type names as rmw_fastrtps puts them on the DDS wire
// ("/ns/name" <-> "rt/ns/name", "pkg/msg/Type" <-> "pkg::msg::dds_::Type_"), and the
// ROS 2 topic-name rules.

#include "endoscan/core/names.hpp"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

namespace endoscan::core {
namespace {

TEST(Names, RosTopicGetsTheRtPrefix) {
  EXPECT_EQ(ros_topic_to_dds("/chatter"), "rt/chatter");
  EXPECT_EQ(ros_topic_to_dds("/PSM1/measured_cp"), "rt/PSM1/measured_cp");
  EXPECT_EQ(ros_topic_to_dds("/stereo/left/image_raw"), "rt/stereo/left/image_raw");
  EXPECT_EQ(ros_topic_to_dds("/tf"), "rt/tf");
}

TEST(Names, RelativeTopicIsTakenFromTheRootNamespace) {
  EXPECT_EQ(ros_topic_to_dds("chatter"), "rt/chatter");
  EXPECT_EQ(ros_topic_to_dds("ns/name"), "rt/ns/name");
  // Relative and absolute spellings of the same name map to the same DDS topic.
  EXPECT_EQ(ros_topic_to_dds("ns/name"), ros_topic_to_dds("/ns/name"));
}

TEST(Names, DdsTopicBackToRos) {
  EXPECT_EQ(dds_topic_to_ros("rt/chatter"), std::optional<std::string>("/chatter"));
  EXPECT_EQ(dds_topic_to_ros("rt/PSM1/measured_cp"),
            std::optional<std::string>("/PSM1/measured_cp"));
  EXPECT_EQ(dds_topic_to_ros("rt/rosout"), std::optional<std::string>("/rosout"));
}

TEST(Names, TopicRoundTrips) {
  const std::vector<std::string> topics = {"/chatter", "/PSM1/measured_cp", "/a/b/c/d",
                                           "/scan/trajectory", "/sim/truth/probe_pose", "/_x"};
  for (const auto& topic : topics) {
    const std::string dds = ros_topic_to_dds(topic);
    EXPECT_EQ(dds.rfind("rt/", 0), 0U) << dds;
    const auto back = dds_topic_to_ros(dds);
    ASSERT_TRUE(back.has_value()) << dds;
    EXPECT_EQ(*back, topic) << "round trip of " << topic << " via " << dds;
  }
}

TEST(Names, NonRosDdsTopicsAreRejected) {
  // Services (request / reply), ROS-internal and foreign DDS topics are not ROS topics.
  for (const char* topic : {"rq/add_two_intsRequest", "rr/add_two_intsReply",
                            "ros_discovery_info", "chatter", "/chatter", "RT/chatter", "r",
                            "", "rt", "xrt/chatter", "DCPSParticipant"}) {
    EXPECT_FALSE(dds_topic_to_ros(topic).has_value())
        << "'" << topic << "' was taken for a ROS topic: " << dds_topic_to_ros(topic).value_or("");
  }
}

TEST(Names, RosTypeToDds) {
  EXPECT_EQ(ros_type_to_dds("geometry_msgs/msg/PoseStamped"),
            "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_EQ(ros_type_to_dds("std_msgs/msg/Header"), "std_msgs::msg::dds_::Header_");
  EXPECT_EQ(ros_type_to_dds("endoscan_msgs/msg/MosaicShift"),
            "endoscan_msgs::msg::dds_::MosaicShift_");
  EXPECT_EQ(ros_type_to_dds("rosgraph_msgs/msg/Clock"), "rosgraph_msgs::msg::dds_::Clock_");
}

TEST(Names, DdsTypeToRos) {
  EXPECT_EQ(dds_type_to_ros("geometry_msgs::msg::dds_::PoseStamped_"),
            std::optional<std::string>("geometry_msgs/msg/PoseStamped"));
  EXPECT_EQ(dds_type_to_ros("sensor_msgs::msg::dds_::Image_"),
            std::optional<std::string>("sensor_msgs/msg/Image"));
}

TEST(Names, TypeRoundTrips) {
  for (const std::string type :
       {"geometry_msgs/msg/PoseStamped", "sensor_msgs/msg/PointCloud2", "tf2_msgs/msg/TFMessage",
        "crtk_msgs/msg/OperatingState", "builtin_interfaces/msg/Time",
        "endoscan_msgs/msg/ScanRequest", "std_msgs/msg/Empty"}) {
    const std::string dds = ros_type_to_dds(type);
    EXPECT_NE(dds.find("::dds_::"), std::string::npos) << dds;
    EXPECT_EQ(dds.back(), '_') << dds;
    const auto back = dds_type_to_ros(dds);
    ASSERT_TRUE(back.has_value()) << dds;
    EXPECT_EQ(*back, type) << "round trip via " << dds;
  }
}

TEST(Names, NonRosDdsTypesAreRejected) {
  for (const char* type : {"", "PoseStamped", "geometry_msgs::msg::PoseStamped",
                           "geometry_msgs::msg::dds_::PoseStamped",  // no trailing '_'
                           "geometry_msgs::msg::dds_::", "DDS::String", "foo_"}) {
    EXPECT_FALSE(dds_type_to_ros(type).has_value())
        << "'" << type << "' was taken for a ROS type: " << dds_type_to_ros(type).value_or("");
  }
}

TEST(Names, ValidTopicNamesHaveNoError) {
  for (const char* topic : {"/chatter", "chatter", "/PSM1/measured_cp", "ns/name", "/a_b/c_1",
                            "/_private", "/x", "/tf_static", "/stereo/left/image_raw"}) {
    EXPECT_EQ(topic_name_error(topic), "") << topic;
  }
}

struct BadTopic {
  const char* name;
  const char* reason_part;  // a word of the expected reason
};

TEST(Names, InvalidTopicNamesSayWhy) {
  const std::vector<BadTopic> cases = {
      {"", "empty"},
      {"/chatter/", "ends with '/'"},
      {"chatter/", "ends with '/'"},
      {"/a//b", "'//'"},
      {"//a", "'//'"},
      {"/a b", "' '"},
      {"/a-b", "'-'"},
      {"/a.b", "'.'"},
      {"/caf\xc3\xa9", "contains"},
      {"/1abc", "digit"},
      {"1abc", "digit"},
      {"/ns/2nd", "digit"},
      {"/ns/ok/3", "digit"},
      {"~/private", "'~'"},
      {"/{node}/x", "'{'"},
  };
  for (const auto& bad : cases) {
    const std::string error = topic_name_error(bad.name);
    EXPECT_FALSE(error.empty()) << "'" << bad.name << "' was accepted";
    EXPECT_NE(error.find(bad.reason_part), std::string::npos)
        << "'" << bad.name << "': reason '" << error << "' does not mention " << bad.reason_part;
  }
}

TEST(Names, DigitsInsideATokenAreFine) {
  EXPECT_EQ(topic_name_error("/PSM1/jaw2/measured_js"), "");
  EXPECT_EQ(topic_name_error("/a1/b2_3"), "");
  EXPECT_EQ(topic_name_error("/_1"), "");
}

}  // namespace
}  // namespace endoscan::core
