#pragma once
/// @file topic_tools.hpp
/// `endoscan topic list|echo|hz`: ROS 2's topic tools over our node layer.

#include <cstddef>
#include <string>

namespace endoscan::cli {

struct TopicListOptions {
  bool show_types = false;  ///< -t: "topic [type]"
  bool include_non_ros = false;
  double wait_s = 2.0;      ///< how long to listen to discovery
};

struct TopicEchoOptions {
  std::string topic;
  std::string type;         ///< "pkg/msg/Type"; empty = take it from discovery
  double wait_s = 10.0;     ///< give up when no publisher is found in this time
  bool full = false;        ///< print whole arrays
  int count = 0;            ///< stop after this many messages; 0 = until Ctrl-C
};

struct TopicHzOptions {
  std::string topic;
  std::string type;
  double wait_s = 10.0;
  std::size_t window = 10000;  ///< messages the statistics cover, like ros2 topic hz -w
  double duration_s = 0.0;     ///< stop after this long; 0 = until Ctrl-C
};

int topic_list(const TopicListOptions& options);
int topic_echo(const TopicEchoOptions& options);
int topic_hz(const TopicHzOptions& options);

}  // namespace endoscan::cli
