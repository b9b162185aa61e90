#pragma once

#include "endoscan/core/component.hpp"

#include <memory>

namespace endoscan::demo {

/// Logs what arrives on /chatter; the talker's counterpart. Removed with it.
class Listener : public core::Component {
 public:
  Listener(core::Node& node, const core::Params& params);

 private:
  std::shared_ptr<core::Subscription<std_msgs::msg::String>> subscription_;
};

}  // namespace endoscan::demo
