#include "demo/talker.hpp"

namespace endoscan::demo {

Talker::Talker(core::Node& node, const core::Params& params)
    : node_(node),
      text_(params.declare("text", "hello", "Text sent before the message number")) {
  const double rate_hz =
      params.declare("rate_hz", 10.0, "Messages per second", core::Range{0.1, 1000.0});
  const std::string topic = params.declare("topic", "/chatter", "Topic to publish on");
  publisher_ = node.create_publisher<std_msgs::msg::String>(topic,
                                                            core::QosProfile::default_profile());
  timer_ = node.create_timer(1.0 / rate_hz, [this] { publish_next(); });
}

void Talker::publish_next() {
  std_msgs::msg::String message;
  message.data(text_ + " " + std::to_string(count_++));
  publisher_->publish(message);
  node_.log().debug("published '{}'", message.data());
}

}  // namespace endoscan::demo
