#pragma once

#include "endoscan/core/component.hpp"

#include <cstdint>
#include <memory>

namespace endoscan::demo {

/// Publishes "hello <n>" on /chatter (std_msgs/String) at `rate_hz`: the smallest user of
/// the node layer, for trying the tools (`endoscan topic echo /chatter`). Removed once the
/// real components exist.
class Talker : public core::Component {
 public:
  Talker(core::Node& node, const core::Params& params);

 private:
  void publish_next();

  core::Node& node_;
  std::string text_;
  std::uint64_t count_ = 0;
  std::shared_ptr<core::Publisher<std_msgs::msg::String>> publisher_;
  std::shared_ptr<core::Timer> timer_;
};

}  // namespace endoscan::demo
