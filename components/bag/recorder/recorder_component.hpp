#pragma once
/// @file recorder_component.hpp
/// The `recorder` component: topics -> an MCAP file with the ROS 2 profile.

#include "endoscan/bag/mcap_writer.hpp"
#include "endoscan/core/component.hpp"
#include "endoscan/core/context.hpp"
#include "endoscan/core/graph.hpp"
#include "endoscan/core/node.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace endoscan::bag {

/// Records the listed topics (or every ROS topic, `all: true`) into `output`, as rosbag2's
/// MCAP storage does: one schema per type with the full `ros2msg` definition (from the .msg
/// files built in), one channel per topic with `offered_qos_profiles`, message data exactly
/// the CDR bytes received, log time = reception time, publish time = the writer's source
/// time. Topics are found by discovery, on a participant of the recorder's own (a
/// participant's discovery listener can only be installed when it is created, and the host's
/// was created before any component), and subscribed with a QoS every publisher matches;
/// topics that appear later are picked up within `discovery_period_s`. A topic whose type
/// has no built-in definition cannot be written as a ROS 2 bag and is skipped with a warning.
/// The file is created when the component starts and closed (summary and footer written)
/// when it is destroyed; a write
/// error (a full disk) stops recording with an error log, leaving a file `endoscan bag
/// recover` can read.
class RecorderComponent : public core::Component {
 public:
  RecorderComponent(core::Node& node, const core::Params& params);
  ~RecorderComponent() override;
  RecorderComponent(const RecorderComponent&) = delete;
  RecorderComponent& operator=(const RecorderComponent&) = delete;

 private:
  struct RecordedTopic {
    std::uint16_t channel_id = 0;
    std::shared_ptr<core::RawSubscription> subscription;
  };

  void declare_options(const core::Params& params);
  core::Status open_discovery();
  bool ensure_open();
  void discover();
  void subscribe(const std::string& topic, const std::vector<core::EndpointInfo>& publishers);
  core::Status add_channel(const std::string& topic, const std::string& type,
                           const std::vector<core::QosProfile>& offers, std::uint16_t* channel_id);
  bool wanted(const std::string& topic) const;
  void on_message(std::uint16_t channel_id, const core::RawMessage& message,
                  const core::MessageInfo& info);
  void on_tick();
  void fail(const core::Status& status);
  void log_progress();

  core::Node& node_;
  std::string output_;
  std::set<std::string> requested_;  ///< resolved topic names; empty with all_
  bool all_ = false;
  McapWriterOptions writer_options_;
  McapWriter writer_;
  bool failed_ = false;
  core::GraphWatcher graph_;
  std::unique_ptr<core::Context> discovery_context_;
  std::map<std::string, std::uint16_t> schema_ids_;  ///< by type
  std::map<std::string, RecordedTopic> topics_;      ///< by topic
  std::set<std::string> skipped_;                    ///< topics whose type we cannot write
  std::int64_t next_progress_ns_ = 0;
  std::int64_t progress_period_ns_ = 0;
  std::shared_ptr<core::Timer> tick_timer_;
  std::shared_ptr<core::Timer> discovery_timer_;
};

/// rosbag2's kind of default name, in the working directory: endoscan_YYYY_MM_DD-HH_MM_SS.mcap.
std::string default_recording_name();

}  // namespace endoscan::bag
