#pragma once
/// @file recorded_message.hpp
/// A recorded message decoded into its generated type, without DDS: for tools that read a
/// recording offline (`endoscan fuse --recording`).

#include "endoscan/bag/mcap_reader.hpp"
#include "endoscan/core/status.hpp"

#include <endoscan/msgs.hpp>

#include <cstring>
#include <string>

namespace endoscan::bag {

/// Decodes `message` (CDR with its encapsulation header, as recorded) into T with the
/// fastddsgen type support; a payload that does not fit T is an error, not a crash.
template <class T>
core::Status decode_recorded(const McapMessageView& message, T* out) {
  typename msgs::MsgTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(message.size));
  if (message.size > 0) std::memcpy(payload.data, message.data, message.size);
  payload.length = static_cast<std::uint32_t>(message.size);
  if (!type.deserialize(&payload, out)) {
    return core::Status::error(std::string("a recorded message is not a valid ") + msgs::MsgTraits<T>::ros_type);
  }
  return core::Status::ok();
}

}  // namespace endoscan::bag
