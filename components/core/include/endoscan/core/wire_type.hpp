#pragma once
/// @file wire_type.hpp
/// One Fast DDS type per DDS type name that carries typed samples and raw CDR alike.

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::core {

/// A serialized sample exactly as on the wire: the 4-byte encapsulation header, then CDR.
struct RawMessage {
  std::vector<std::uint8_t> bytes;
};

/// What a writer hands to, and a reader receives from, a WireType: either a generated
/// message object or raw bytes.
struct WireSample {
  void* typed = nullptr;      ///< the generated class instance, when not raw
  RawMessage* raw = nullptr;  ///< when set, the bytes are copied verbatim
};

/// The Fast DDS TopicDataType registered for a DDS type name. A participant may register a
/// type name once, but in one process the recorder wants raw bytes of a topic that a
/// composed component reads typed; so this type serializes either way, delegating typed
/// samples to the fastddsgen PubSubType (which may be attached later than the raw use).
/// It sends no XTypes type information, like ROS 2 endpoints.
class WireType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit WireType(const std::string& dds_type_name);

  /// Attaches the generated type; later calls with the same type are no-ops.
  void attach_typed(const std::shared_ptr<eprosima::fastdds::dds::TopicDataType>& typed);
  bool has_typed() const { return typed_.load() != nullptr; }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;

 private:
  std::atomic<eprosima::fastdds::dds::TopicDataType*> typed_{nullptr};
  std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed_owner_;
};

}  // namespace endoscan::core
