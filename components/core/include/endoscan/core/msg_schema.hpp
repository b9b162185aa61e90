#pragma once
/// @file msg_schema.hpp
/// ROS 2 message definitions (.msg text) without DDS: parse them, write the rosbag2/MCAP
/// `ros2msg` schema text for a type, and print any CDR payload of a known type as YAML the
/// way `ros2 topic echo` does. Backs `endoscan topic echo`, the MCAP recorder and the bag reader.
///
/// Embedded definitions: cmake/EmbedMsgDefs.cmake (`endoscan_embed_msg_defs`) generates a .cpp
/// that includes this header and defines, in namespace endoscan::core,
///   const EmbeddedMsgDef kEmbeddedMsgDefs[];   // one entry per idl/<pkg>/msg/<Type>.msg, sorted
///                                              // by path, then a {nullptr, nullptr} terminator
///   const std::size_t kEmbeddedMsgDefCount;    // number of entries before the terminator
/// MsgSchemaRegistry::builtin() loads them; any target linking msg_schema.cpp must link that file.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "endoscan/core/status.hpp"

namespace endoscan::core {

/// One field of a message. `type` is a primitive name ("float64", "string", "wstring", ...) or a
/// full nested type "pkg/msg/Type" (bare `Type` resolved to the same package, bare `Header` to
/// std_msgs/msg/Header). Array suffixes are split off into the flags below.
struct MsgField {
  std::string name;
  std::string type;
  bool is_array = false;        ///< fixed size T[N]
  bool is_sequence = false;     ///< T[] or bounded T[<=N]
  uint32_t array_size = 0;      ///< N of T[N]
  uint32_t sequence_bound = 0;  ///< N of T[<=N]; 0 = unbounded
  uint32_t string_bound = 0;    ///< N of string<=N / wstring<=N; 0 = unbounded
};

/// A constant `type NAME=value`; `value` is the text after '=' (quotes of a string value removed).
struct MsgConstant {
  std::string type, name, value;
};

/// A parsed .msg: its canonical name "pkg/msg/Type", the original text (kept byte for byte,
/// because it is what goes into the MCAP schema), and its fields and constants in file order.
struct MsgDefinition {
  std::string full_type;
  std::string text;
  std::vector<MsgField> fields;
  std::vector<MsgConstant> constants;
};

/// One embedded .msg file, as written by the generated file (see the file comment).
struct EmbeddedMsgDef {
  const char* full_type;  ///< "pkg/msg/Type"
  const char* text;       ///< the .msg file contents
};
extern const EmbeddedMsgDef kEmbeddedMsgDefs[];
extern const std::size_t kEmbeddedMsgDefCount;

/// True for the .msg primitive type names: bool byte char int8..uint64 float32 float64 string
/// wstring (without a bound or array suffix).
bool is_primitive_msg_type(std::string_view type_name);

/// "pkg/msg/Type" for "pkg/msg/Type" or "pkg/Type"; nullopt if the name is not of that shape.
std::optional<std::string> canonical_msg_type(std::string_view type_name);

/// A set of message definitions keyed by "pkg/msg/Type". Definitions may be added in any order:
/// nested types are resolved when used, so a missing dependency shows up as nullopt from
/// mcap_schema_text() or as an error from cdr_to_yaml(), naming the missing type. Adding a type
/// that is already known replaces it (a bag's schemas repeat std_msgs/Header and friends).
/// Not thread-safe for concurrent add(); concurrent const use is fine, and builtin() is an
/// immutable instance built on first use.
class MsgSchemaRegistry {
 public:
  /// Every idl/<pkg>/msg/<Type>.msg of the source tree, embedded at build time.
  static const MsgSchemaRegistry& builtin();

  /// Parses `msg_text` as the definition of `full_type` ("pkg/msg/Type" or "pkg/Type").
  /// On error nothing is added and the message names the type, the line and the reason.
  Status add(const std::string& full_type, const std::string& msg_text);

  /// Splits a `ros2msg` MCAP schema (root text, then "====...\nMSG: pkg/Type\n" sections) and
  /// adds the root as `root_type` and every section under its own name. Inverse of
  /// mcap_schema_text(): the texts come back byte for byte.
  Status add_mcap_schema(const std::string& root_type, std::string_view schema_text);

  /// Accepts "pkg/msg/Type" and "pkg/Type"; nullptr if unknown.
  const MsgDefinition* find(std::string_view full_type) const;

  /// The rosbag2 `ros2msg` schema: the root .msg text, then each dependency once, depth first
  /// in field order, each as "\n" + 80 '=' + "\n" + "MSG: pkg/Type\n" + its text. The "\n"
  /// before each separator is what rosbag2 writes, so that a text without a final newline
  /// still leaves the separator on a line of its own. nullopt if the type or a dependency is
  /// unknown.
  std::optional<std::string> mcap_schema_text(std::string_view full_type) const;

  /// All known types ("pkg/msg/Type"), sorted.
  std::vector<std::string> types() const;

  /// Errors from loading the embedded definitions in builtin() (empty when all parsed); a bad
  /// .msg must not take the whole registry down, but tests check this is empty.
  const std::vector<std::string>& load_errors() const { return load_errors_; }

 private:
  std::map<std::string, MsgDefinition, std::less<>> definitions_;
  std::vector<std::string> load_errors_;
};

/// How cdr_to_yaml() prints.
struct PrintOptions {
  /// Longer arrays and sequences print the first N elements, then one `- '... (M more)'` line;
  /// 0 = no limit. The elements left out are still checked against the payload.
  size_t max_array_elements = 16;
};

/// Decodes a full serialized payload (4-byte encapsulation header first: 00 01 = CDR little
/// endian, 00 00 = big endian; plain XCDR1 only) of `full_type` into YAML laid out like
/// `ros2 topic echo`: nested structs indented two spaces, sequences as `- v` lines (`[]` when
/// empty), strings single-quoted, floats in their shortest round-trip form, bool as true/false,
/// byte and char as numbers. No trailing "---".
/// Errors name the field path where the payload ran out or went wrong ("data ended inside
/// pose.orientation.w"), or the unknown type. Never reads outside [data, data + size), and
/// rejects a sequence count that cannot fit in the remaining bytes before allocating anything.
/// Bytes left over after the message (CDR end padding) are ignored. On error `*out` holds the
/// YAML decoded up to the failure, which helps when looking at a bad payload.
Status cdr_to_yaml(const MsgSchemaRegistry& registry, std::string_view full_type,
                   const uint8_t* data, size_t size, const PrintOptions& options,
                   std::string* out);

}  // namespace endoscan::core
