#include "demo/listener.hpp"

namespace endoscan::demo {

Listener::Listener(core::Node& node, const core::Params& params) {
  const std::string topic = params.declare("topic", "/chatter", "Topic to listen to");
  subscription_ = node.create_subscription<std_msgs::msg::String>(
      topic, core::QosProfile::default_profile(),
      [&node](const std_msgs::msg::String& message) {
        node.log().info("heard '{}'", message.data());
      });
}

}  // namespace endoscan::demo
