// `endoscan record`, `endoscan play` and `endoscan bag info|recover`: rosbag2's verbs over
// our MCAP writer and reader (components/bag).
#include "bag_commands.hpp"
#include "registry.hpp"

#include "bag_player.hpp"
#include "recorder_component.hpp"
#include "endoscan/bag/bag_info.hpp"
#include "endoscan/core/host.hpp"
#include "endoscan/core/logging.hpp"

#include <atomic>
#include <cstdio>
#include <thread>

namespace endoscan::cli {
namespace {

constexpr double kPollS = 0.1;

struct RecordOptions {
  std::string output;
  std::vector<std::string> topics;
  bool all = false;
  std::string compression = "zstd";
  double duration_s = 0.0;
  std::vector<std::string> param_files;
};

std::string yaml_string_list(const std::vector<std::string>& items) {
  std::string text = "[";
  for (const auto& item : items) text += (text.size() > 1 ? ", \"" : "\"") + item + "\"";
  return text + "]";
}

core::Status make_context(const std::string& name, std::unique_ptr<core::Context>* context) {
  core::ContextOptions options;
  options.participant_name = name;
  core::Status status = core::ContextOptions::from_environment(&options);
  if (status) status = core::Context::create(options, context);
  return status;
}

// Requested topics that never had a publisher: they are not in the file.
std::vector<std::string> missing_topics(const RecordOptions& options, const bag::BagSummary& summary) {
  std::vector<std::string> missing;
  for (const auto& topic : options.topics) {
    const bool found = std::any_of(summary.topics.begin(), summary.topics.end(),
                                   [&](const bag::TopicSummary& t) { return t.topic == topic; });
    if (!found) missing.push_back(topic);
  }
  return missing;
}

int report_recording(const RecordOptions& options) {
  bag::BagSummary summary;
  if (core::Status status = bag::summarize_bag(options.output, &summary); !status) {
    core::logger("record")->error("{}", status.message());
    return 1;
  }
  std::fputs(bag::format_bag_summary(summary).c_str(), stdout);
  const auto missing = missing_topics(options, summary);
  for (const auto& topic : missing) {
    core::logger("record")->error("no publisher of {} was found: it is not in the recording "
                                  "(check the name with endoscan topic list)", topic);
  }
  return missing.empty() && summary.complete ? 0 : 1;
}

int record(RecordOptions options) {
  if (options.topics.empty() && !options.all) {
    core::logger("record")->error("name the topics to record, or --all");
    return 2;
  }
  if (options.output.empty()) options.output = bag::default_recording_name();
  core::ComponentSpec spec;
  spec.component = "recorder";
  spec.param_files = options.param_files;
  spec.overrides = {{"output", "\"" + options.output + "\""},
                    {"topics", yaml_string_list(options.topics)},
                    {"all", options.all ? "true" : "false"},
                    {"compression", options.compression}};
  std::unique_ptr<core::Context> context;
  if (core::Status status = make_context("record", &context); !status) {
    core::logger("record")->error("{}", status.message());
    return 2;
  }
  {
    core::ComponentHost host(component_registry(), std::move(context));
    if (core::Status status = host.add(spec); !status) {
      core::logger("record")->error("{}", status.message());
      return 2;
    }
    host.start_all();
    core::wait_for_shutdown_signal(options.duration_s);  // 0: until Ctrl-C
    host.stop_all();
  }
  return report_recording(options);
}

int play(const std::string& path, const bag::PlayOptions& options) {
  std::unique_ptr<core::Context> context;
  if (core::Status status = make_context("play", &context); !status) {
    core::logger("play")->error("{}", status.message());
    return 2;
  }
  core::Node node(*context, "player", core::Params());
  bag::BagPlayer player(node, options);
  bag::PlayReport report;
  core::Status result;
  std::atomic<bool> done{false};
  std::thread worker([&] {
    result = player.play(path, &report);
    done = true;
  });
  while (!done && core::wait_for_shutdown_signal(kPollS) == 0) {
  }
  player.stop();
  worker.join();
  if (!result) {
    core::logger("play")->error("{}", result.message());
    return 2;
  }
  core::logger("play")->info("published {} messages ({:.1f} s of the recording){}", report.published,
                             report.recording_span_s, report.stopped ? ", stopped early" : "");
  return report.damage.empty() ? 0 : 1;
}

int bag_info(const std::string& path) {
  bag::BagSummary summary;
  if (core::Status status = bag::summarize_bag(path, &summary); !status) {
    std::fprintf(stderr, "error: %s\n", status.message().c_str());
    return 2;
  }
  std::fputs(bag::format_bag_summary(summary).c_str(), stdout);
  return summary.complete ? 0 : 1;
}

int bag_recover(const std::string& input, std::string output) {
  if (output.empty()) {
    output = input.size() > 5 && input.compare(input.size() - 5, 5, ".mcap") == 0
                 ? input.substr(0, input.size() - 5) + ".recovered.mcap"
                 : input + ".recovered.mcap";
  }
  bag::RecoverReport report;
  if (core::Status status = bag::recover_bag(input, output, bag::McapWriterOptions{}, &report); !status) {
    std::fprintf(stderr, "error: %s\n", status.message().c_str());
    return 2;
  }
  std::printf("recovered %llu messages on %llu topics (%llu of %llu bytes readable) into %s\n",
              static_cast<unsigned long long>(report.messages), static_cast<unsigned long long>(report.channels),
              static_cast<unsigned long long>(report.kept_bytes), static_cast<unsigned long long>(report.input_bytes),
              output.c_str());
  if (!report.stopped_because.empty()) std::printf("the input stopped: %s\n", report.stopped_because.c_str());
  return 0;
}

}  // namespace

void add_record_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<RecordOptions>();
  CLI::App* cmd = app.add_subcommand("record", "Record topics to an MCAP file (ROS 2 profile), like ros2 bag record");
  cmd->add_option("topics", options->topics, "Topics to record");
  cmd->add_flag("-a,--all", options->all, "Record every topic");
  cmd->add_option("-o,--output", options->output, "Output file (default: endoscan_<date>-<time>.mcap)");
  cmd->add_option("--compression", options->compression, "Chunk compression")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
  cmd->add_option("--duration", options->duration_s, "Stop after this many seconds (default: at Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--params", options->param_files, "Recorder parameter YAML (chunk size, ...)")
      ->check(CLI::ExistingFile);
  cmd->callback([options, action] { *action = [options] { return record(*options); }; });
}

void add_play_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<bag::PlayOptions>();
  auto path = std::make_shared<std::string>();
  auto no_clock = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("play", "Republish an MCAP recording with its timing, like ros2 bag play");
  cmd->add_option("file", *path, "The recording")->required();
  cmd->add_option("-r,--rate", options->rate, "Speed factor (2 = twice as fast)")->check(CLI::PositiveNumber);
  cmd->add_flag("-l,--loop", options->loop, "Play again from the start at the end, until Ctrl-C");
  cmd->add_option("--topics", options->topics, "Play only these topics");
  cmd->add_option("--start", options->start_s, "Skip the first S seconds")->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", options->duration_s, "Play D seconds")->check(CLI::NonNegativeNumber);
  cmd->add_option("--delay", options->delay_s, "Seconds between creating the publishers and the first message")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-clock", *no_clock, "Do not publish /clock from the recording's times");
  cmd->callback([options, path, no_clock, action] {
    options->publish_clock = !*no_clock;
    *action = [options, path] { return play(*path, *options); };
  });
}

void add_bag_command(CLI::App& app, Action* action) {
  CLI::App* bag = app.add_subcommand("bag", "Inspect and repair recordings, like ros2 bag");
  bag->require_subcommand(1);
  auto info_path = std::make_shared<std::string>();
  CLI::App* info = bag->add_subcommand("info", "Topics, types, counts, rates and duration of a recording");
  info->add_option("file", *info_path, "The recording")->required();
  info->callback([info_path, action] { *action = [info_path] { return bag_info(*info_path); }; });
  auto input = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  CLI::App* recover = bag->add_subcommand("recover", "Rewrite a cut-off recording (killed, disk full) as a complete file");
  recover->add_option("file", *input, "The damaged recording")->required();
  recover->add_option("-o,--output", *output, "The new file (default: <file>.recovered.mcap)");
  recover->callback([input, output, action] { *action = [input, output] { return bag_recover(*input, *output); }; });
}

}  // namespace endoscan::cli
