#include "endoscan/bag/bag_info.hpp"
#include "endoscan/bag/mcap_reader.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <system_error>

namespace endoscan::bag {
namespace {

/// Copies schemas and channels into the output the first time a message needs them, so the
/// recovered file has exactly what its messages use, under the same topics and metadata.
class Copier {
 public:
  Copier(const McapReader& reader, McapWriter& writer) : reader_(reader), writer_(writer) {}

  core::Status copy(const McapMessageView& message) {
    std::uint16_t channel_id = 0;
    if (core::Status status = output_channel(message.channel_id, &channel_id); !status) return status;
    return writer_.write(channel_id, message.log_time_ns, message.publish_time_ns, message.data,
                         message.size);
  }
  std::size_t channels() const { return channels_.size(); }

 private:
  core::Status output_channel(std::uint16_t input_id, std::uint16_t* output_id) {
    if (auto it = channels_.find(input_id); it != channels_.end()) {
      *output_id = it->second;
      return core::Status::ok();
    }
    const McapChannel& channel = reader_.channels().at(input_id);
    std::uint16_t schema_id = 0;
    if (const McapSchema* schema = reader_.schema_of(channel); schema != nullptr) {
      if (core::Status status = output_schema(*schema, &schema_id); !status) return status;
    }
    if (core::Status status = writer_.add_channel(schema_id, channel.topic, channel.message_encoding,
                                                  channel.metadata, output_id);
        !status) {
      return status;
    }
    channels_[input_id] = *output_id;
    return core::Status::ok();
  }

  core::Status output_schema(const McapSchema& schema, std::uint16_t* output_id) {
    if (auto it = schemas_.find(schema.id); it != schemas_.end()) {
      *output_id = it->second;
      return core::Status::ok();
    }
    core::Status status = writer_.add_schema(schema.name, schema.encoding, schema.data, output_id);
    if (status) schemas_[schema.id] = *output_id;
    return status;
  }

  const McapReader& reader_;
  McapWriter& writer_;
  std::map<std::uint16_t, std::uint16_t> schemas_, channels_;
};

}  // namespace

core::Status recover_bag(const std::string& input, const std::string& output,
                         const McapWriterOptions& options, RecoverReport* report) {
  *report = RecoverReport{};
  std::error_code error;
  if (std::filesystem::equivalent(input, output, error)) {
    return core::Status::error("recover: the output must be a new file, not " + input);
  }
  McapReader reader;
  if (core::Status status = reader.open(input); !status) return status;
  report->input_bytes = reader.file_size();
  const std::string part = output + ".part";
  McapWriter writer;
  if (core::Status status = writer.open(part, options); !status) return status;
  Copier copier(reader, writer);
  core::Status copy_status;
  McapReadReport read;
  const core::Status read_status = reader.read_messages(
      [&](const McapMessageView& message) {
        copy_status = copier.copy(message);
        return copy_status.is_ok();
      },
      &read);
  core::Status status = copy_status ? writer.close() : copy_status;
  if (status) {
    std::filesystem::rename(part, output, error);
    if (error) status = core::Status::error("cannot rename " + part + " to " + output + ": " + error.message());
  }
  if (!status) {
    (void)writer.close();
    std::filesystem::remove(part, error);
    return status;
  }
  report->messages = read.messages;
  report->channels = copier.channels();
  report->kept_bytes = read.valid_bytes;
  if (!read_status) report->stopped_because = read_status.message();
  return core::Status::ok();
}

}  // namespace endoscan::bag
