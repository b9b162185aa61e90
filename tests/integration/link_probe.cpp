// Test probe for the virtual-LAN test, run on the host-PC side: records the stamp of every
// /pcle/image frame pcle_bridge publishes there and of every /mosaic/shift that comes back from
// the mosaic PC (one per frame the mosaicker processed, stamped with that frame's stamp and
// numbered within its region), with the shift's DDS source and reception times, and the frame
// counts of /mosaic/info. On SIGINT or
// SIGTERM it writes them as JSON to the file named on its command line and exits.
#include "endoscan/core/host.hpp"
#include "endoscan/core/node.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace {

using Q = endoscan::core::QosProfile;

/// What the probe saw, filled on the node's executor and read once it has stopped.
struct Record {
  std::mutex mutex;
  std::vector<std::int64_t> pcle_stamps_ns;
  std::vector<std::int64_t> shift_stamps_ns;
  std::vector<std::uint64_t> shift_sequences;  ///< the mosaicker's frame count in the region
  std::vector<std::string> shift_regions;
  std::vector<std::int64_t> shift_delays_ns;  ///< reception minus source time, per shift
  std::map<std::string, std::uint64_t> mosaic_frames;  ///< newest frame_count per region
  bool announced = false;

  nlohmann::json to_json() {
    std::lock_guard<std::mutex> lock(mutex);
    return {{"pcle_stamps_ns", pcle_stamps_ns},
            {"shift_stamps_ns", shift_stamps_ns},
            {"shift_sequences", shift_sequences},
            {"shift_regions", shift_regions},
            {"shift_delays_ns", shift_delays_ns},
            {"mosaic_frames", mosaic_frames}};
  }
  // The test waits for this line: from then on both topics are matched and flowing.
  void announce_once_flowing() {
    if (announced || pcle_stamps_ns.empty() || shift_stamps_ns.empty()) return;
    announced = true;
    std::printf("link_probe: ready\n");
    std::fflush(stdout);
  }
};

std::vector<std::shared_ptr<endoscan::core::SubscriptionBase>> subscribe(endoscan::core::Node& node, Record* record) {
  std::vector<std::shared_ptr<endoscan::core::SubscriptionBase>> subscriptions;
  subscriptions.push_back(node.create_subscription<sensor_msgs::msg::Image>(
      "/pcle/image", Q::sensor_data().with_depth(64), [record](const sensor_msgs::msg::Image& m) {
        std::lock_guard<std::mutex> lock(record->mutex);
        record->pcle_stamps_ns.push_back(endoscan::core::from_time_msg(m.header().stamp()));
        record->announce_once_flowing();
      }));
  // Depth 1000: a stall of this probe must not lose shifts that did cross the link.
  subscriptions.push_back(node.create_subscription<endoscan_msgs::msg::MosaicShift>(
      "/mosaic/shift", Q::default_profile().with_depth(1000),
      [record](const endoscan_msgs::msg::MosaicShift& m, const endoscan::core::MessageInfo& info) {
        std::lock_guard<std::mutex> lock(record->mutex);
        record->shift_stamps_ns.push_back(endoscan::core::from_time_msg(m.header().stamp()));
        record->shift_sequences.push_back(m.frame_sequence());
        record->shift_regions.push_back(m.region_id());
        record->shift_delays_ns.push_back(info.reception_timestamp_ns - info.source_timestamp_ns);
        record->announce_once_flowing();
      }));
  subscriptions.push_back(node.create_subscription<endoscan_msgs::msg::MosaicInfo>(
      "/mosaic/info", Q::default_profile(), [record](const endoscan_msgs::msg::MosaicInfo& m) {
        std::lock_guard<std::mutex> lock(record->mutex);
        record->mosaic_frames[m.region_id()] = m.frame_count();
      }));
  return subscriptions;
}

}  // namespace

int main(int argc, char** argv) {
  endoscan::core::block_shutdown_signals();
  if (argc != 2) {
    std::fprintf(stderr, "usage: link_probe <output.json>\n");
    return 2;
  }
  endoscan::core::ContextOptions options;
  options.participant_name = "link_probe";
  std::unique_ptr<endoscan::core::Context> context;
  auto status = endoscan::core::ContextOptions::from_environment(&options);
  if (status) status = endoscan::core::Context::create(options, &context);
  if (!status) {
    std::fprintf(stderr, "link_probe: %s\n", status.message().c_str());
    return 2;
  }
  endoscan::core::Node node(*context, "link_probe", endoscan::core::Params());
  Record record;
  const auto subscriptions = subscribe(node, &record);
  node.start();
  endoscan::core::wait_for_shutdown_signal();
  node.stop();
  std::ofstream(argv[1]) << record.to_json().dump() << "\n";
  return 0;
}
