// Test peer for the two-process integration tests: relays sensor_msgs/Image from one topic
// to another through the node layer, in its own process (own participant), so a test can
// check that large samples cross the process boundary intact on a given transport.
#include "endoscan/core/host.hpp"
#include "endoscan/core/node.hpp"

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  endoscan::core::block_shutdown_signals();
  if (argc != 3) {
    std::fprintf(stderr, "usage: wire_peer <in topic> <out topic>\n");
    return 2;
  }
  endoscan::core::ContextOptions options;
  options.participant_name = "wire_peer";
  std::unique_ptr<endoscan::core::Context> context;
  auto status = endoscan::core::ContextOptions::from_environment(&options);
  if (status) status = endoscan::core::Context::create(options, &context);
  if (!status) {
    std::fprintf(stderr, "%s\n", status.message().c_str());
    return 2;
  }
  endoscan::core::Node node(*context, "wire_peer", endoscan::core::Params());
  const auto qos = endoscan::core::QosProfile::default_profile();
  auto out = node.create_publisher<sensor_msgs::msg::Image>(argv[2], qos);
  auto in = node.create_subscription<sensor_msgs::msg::Image>(
      argv[1], qos, [&out](const sensor_msgs::msg::Image& image) { out->publish(image); });
  node.start();
  endoscan::core::wait_for_shutdown_signal();
  node.stop();
  return 0;
}
