#include "endoscan/core/wire_type.hpp"

#include <algorithm>
#include <cstring>

namespace endoscan::core {
namespace {
// Payload pools start at this size and grow on demand (PREALLOCATED_WITH_REALLOC).
constexpr std::uint32_t kInitialPayloadBytes = 512;
}  // namespace

using eprosima::fastrtps::rtps::SerializedPayload_t;

WireType::WireType(const std::string& dds_type_name) {
  setName(dds_type_name.c_str());
  m_typeSize = kInitialPayloadBytes;
  m_isGetKeyDefined = false;
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

void WireType::attach_typed(const std::shared_ptr<eprosima::fastdds::dds::TopicDataType>& typed) {
  if (typed_.load() != nullptr) return;
  m_typeSize = std::max(m_typeSize, typed->m_typeSize);
  typed_owner_ = typed;
  typed_.store(typed_owner_.get());
}

bool WireType::serialize(void* data, SerializedPayload_t* payload) {
  auto* sample = static_cast<WireSample*>(data);
  if (sample->raw == nullptr) {
    auto* typed = typed_.load();
    return typed != nullptr && typed->serialize(sample->typed, payload);
  }
  const auto& bytes = sample->raw->bytes;
  if (bytes.size() < 4 || bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, bytes.data(), bytes.size());
  payload->length = static_cast<std::uint32_t>(bytes.size());
  // Byte 1 of the encapsulation header: 0x01 little endian, 0x00 big endian.
  payload->encapsulation = bytes[1] == 0x01 ? CDR_LE : CDR_BE;
  return true;
}

bool WireType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* sample = static_cast<WireSample*>(data);
  if (sample->raw == nullptr) {
    auto* typed = typed_.load();
    return typed != nullptr && typed->deserialize(payload, sample->typed);
  }
  sample->raw->bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> WireType::getSerializedSizeProvider(void* data) {
  auto* sample = static_cast<WireSample*>(data);
  if (sample->raw == nullptr) {
    auto* typed = typed_.load();
    if (typed == nullptr) return [] { return 0U; };
    return typed->getSerializedSizeProvider(sample->typed);
  }
  const auto size = static_cast<std::uint32_t>(sample->raw->bytes.size());
  return [size] { return size; };
}

// Fast DDS creates samples only for APIs we do not use (loans, create_data); a raw sample
// is the one kind we can make without knowing the type.
void* WireType::createData() {
  auto* raw = new RawMessage();
  return new WireSample{nullptr, raw};
}

void WireType::deleteData(void* data) {
  auto* sample = static_cast<WireSample*>(data);
  delete sample->raw;
  delete sample;
}

bool WireType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) { return false; }

}  // namespace endoscan::core
