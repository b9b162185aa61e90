/// @file cdr_yaml.cpp
/// CDR (plain XCDR1, as rmw_fastrtps writes it) to `ros2 topic echo`-style YAML, driven by the
/// parsed .msg definitions. Payloads come off the network and out of files, so every read is
/// bounds-checked and every count is checked against the bytes left before it is trusted.

#include <algorithm>
#include <array>
#include <charconv>
#include <cstring>
#include <map>
#include <set>

#include "endoscan/core/msg_schema.hpp"

namespace endoscan::core {
namespace {

enum class Primitive {
  kBool, kByte, kChar, kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kInt64, kUint64,
  kFloat32, kFloat64, kString, kWString
};

struct PrimitiveInfo {
  std::string_view name;
  Primitive kind;
  size_t size_bytes;  // on the wire; strings: their uint32 length prefix
};

constexpr std::array<PrimitiveInfo, 15> kPrimitives{{
    {"bool", Primitive::kBool, 1},       {"byte", Primitive::kByte, 1},
    {"char", Primitive::kChar, 1},       {"int8", Primitive::kInt8, 1},
    {"uint8", Primitive::kUint8, 1},     {"int16", Primitive::kInt16, 2},
    {"uint16", Primitive::kUint16, 2},   {"int32", Primitive::kInt32, 4},
    {"uint32", Primitive::kUint32, 4},   {"int64", Primitive::kInt64, 8},
    {"uint64", Primitive::kUint64, 8},   {"float32", Primitive::kFloat32, 4},
    {"float64", Primitive::kFloat64, 8}, {"string", Primitive::kString, 4},
    {"wstring", Primitive::kWString, 4},
}};

const PrimitiveInfo* find_primitive(std::string_view name) {
  for (const PrimitiveInfo& info : kPrimitives) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

bool is_fixed_size(const PrimitiveInfo& info) {
  return info.kind != Primitive::kString && info.kind != Primitive::kWString;
}

// Bounds-checked reads from the CDR body (the bytes after the encapsulation header, which is
// also the origin XCDR1 aligns to).
class CdrReader {
 public:
  CdrReader(const uint8_t* body, size_t size_bytes, bool big_endian)
      : body_(body), size_bytes_(size_bytes), big_endian_(big_endian) {}

  size_t remaining() const { return size_bytes_ - pos_; }
  size_t position() const { return pos_; }

  bool align(size_t alignment) {
    const size_t padding = (alignment - pos_ % alignment) % alignment;
    return skip(padding);
  }

  bool skip(size_t count_bytes) {
    if (count_bytes > remaining()) return false;
    pos_ += count_bytes;
    return true;
  }

  // An unsigned integer of 1, 2, 4 or 8 bytes, aligned to its size.
  bool read_uint(size_t size, uint64_t* value) {
    if (!align(size) || remaining() < size) return false;
    uint64_t result = 0;
    for (size_t i = 0; i < size; ++i) {
      const uint64_t byte = body_[pos_ + (big_endian_ ? i : size - 1 - i)];
      result = (result << 8) | byte;
    }
    pos_ += size;
    *value = result;
    return true;
  }

  bool read_bytes(size_t count_bytes, const uint8_t** bytes) {
    if (count_bytes > remaining()) return false;
    *bytes = body_ + pos_;
    pos_ += count_bytes;
    return true;
  }

 private:
  const uint8_t* body_;
  size_t size_bytes_;
  size_t pos_ = 0;
  bool big_endian_;
};

// PyYAML's float style, which ros2 topic echo uses: shortest round-trip digits, always with a
// '.' ("1.0", "1.0e+20"), and .inf / .nan.
template <typename Float>
std::string format_float(Float value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  if (text == "inf" || text == "-inf") return text.insert(text.size() - 3, ".");
  if (text == "nan" || text == "-nan") return ".nan";
  if (text.find('.') != std::string::npos) return text;
  const size_t exponent = text.find('e');
  return exponent == std::string::npos ? text + ".0" : text.insert(exponent, ".0");
}

std::string double_quoted(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string quoted = "\"";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      quoted.append(1, '\\').append(1, c);
    } else if (byte < 0x20 || byte == 0x7f) {
      quoted.append("\\x").append(1, kHex[byte >> 4]).append(1, kHex[byte & 0xf]);
    } else {
      quoted.append(1, c);
    }
  }
  return quoted + "\"";
}

// Single quotes as asked for; control characters cannot be written inside single quotes in
// YAML, so such strings fall back to double quotes with escapes.
std::string quote_string(std::string_view text) {
  const bool has_control = std::any_of(text.begin(), text.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return (byte < 0x20 && c != '\t') || byte == 0x7f;
  });
  if (has_control) return double_quoted(text);
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') quoted.push_back('\'');  // YAML escapes ' inside single quotes as ''
    quoted.push_back(c);
  }
  return quoted + "'";
}

template <typename Signed, typename Unsigned>
std::string signed_text(uint64_t raw) {
  Signed value;
  const auto bits = static_cast<Unsigned>(raw);
  std::memcpy(&value, &bits, sizeof value);  // two's complement reinterpretation, no UB
  return std::to_string(value);
}

template <typename Float, typename Bits>
std::string float_text(uint64_t raw) {
  Float value;
  const auto bits = static_cast<Bits>(raw);
  std::memcpy(&value, &bits, sizeof value);
  return format_float(value);
}

std::string fixed_primitive_text(Primitive kind, uint64_t raw) {
  switch (kind) {
    case Primitive::kBool: return raw != 0 ? "true" : "false";
    case Primitive::kInt8: return signed_text<int8_t, uint8_t>(raw);
    case Primitive::kInt16: return signed_text<int16_t, uint16_t>(raw);
    case Primitive::kInt32: return signed_text<int32_t, uint32_t>(raw);
    case Primitive::kInt64: return signed_text<int64_t, uint64_t>(raw);
    case Primitive::kFloat32: return float_text<float, uint32_t>(raw);
    case Primitive::kFloat64: return float_text<double, uint64_t>(raw);
    default: return std::to_string(raw);  // byte, char and the unsigned integers
  }
}

uint64_t saturating_add(uint64_t a, uint64_t b) { return a > UINT64_MAX - b ? UINT64_MAX : a + b; }

uint64_t saturating_mul(uint64_t a, uint64_t b) {
  return b != 0 && a > UINT64_MAX / b ? UINT64_MAX : a * b;
}

// Appends ".name" or "[i]" to the field path for as long as it lives.
class PathScope {
 public:
  PathScope(std::string* path, std::string_view segment) : path_(path), old_size_(path->size()) {
    if (!path->empty() && segment.front() != '[') path->append(".");
    path->append(segment);
  }
  ~PathScope() { path_->resize(old_size_); }
  PathScope(const PathScope&) = delete;
  PathScope& operator=(const PathScope&) = delete;

 private:
  std::string* path_;
  size_t old_size_;
};

// Walks one payload against its definitions and writes the YAML. Types are checked up front
// (all known, none containing itself), so decoding can recurse without a depth guard.
class YamlDecoder {
 public:
  YamlDecoder(const MsgSchemaRegistry& registry, const MsgDefinition& root, CdrReader reader,
              const PrintOptions& options, std::string* out)
      : registry_(registry), root_(root), reader_(reader), options_(options), out_(out) {}

  Status run() {
    std::vector<std::string> stack;
    Status status = check_types(root_, &stack);
    if (!status.is_ok()) return status;
    if (!root_.fields.empty()) return print_struct_fields(root_, 0);
    status = read_empty_struct();
    if (status.is_ok()) out_->append("{}\n");
    return status;
  }

 private:
  Status fail(const std::string& what) const {
    return Status::error("cannot decode " + root_.full_type + ": " + what);
  }

  Status ended() const {
    return fail("data ended inside " + (path_.empty() ? std::string("the message") : path_) +
                " (at byte " + std::to_string(reader_.position() + 4) + " of the payload)");
  }

  Status check_types(const MsgDefinition& def, std::vector<std::string>* stack) {
    if (std::find(stack->begin(), stack->end(), def.full_type) != stack->end()) {
      return fail("type " + def.full_type + " contains itself");
    }
    if (checked_.count(def.full_type) != 0) return Status::ok();
    stack->push_back(def.full_type);
    for (const MsgField& field : def.fields) {
      if (find_primitive(field.type) != nullptr) continue;
      const MsgDefinition* nested = registry_.find(field.type);
      if (nested == nullptr) {
        return fail("unknown type " + field.type + " (field " + def.full_type + "." +
                    field.name + ")");
      }
      Status status = check_types(*nested, stack);
      if (!status.is_ok()) return status;
    }
    stack->pop_back();
    checked_.insert(def.full_type);
    return Status::ok();
  }

  // The fewest bytes one element can take (alignment left out, so a lower bound): what a
  // sequence count is checked against before anything is sized from it.
  uint64_t min_size_bytes(const MsgField& field) {
    if (field.is_sequence) return 4;
    const uint64_t element = min_element_size_bytes(field);
    return field.is_array ? saturating_mul(element, field.array_size) : element;
  }

  uint64_t min_element_size_bytes(const MsgField& field) {
    if (const PrimitiveInfo* info = find_primitive(field.type)) return info->size_bytes;
    const auto cached = min_size_cache_.find(field.type);
    if (cached != min_size_cache_.end()) return cached->second;
    const MsgDefinition& nested = *registry_.find(field.type);
    uint64_t total = nested.fields.empty() ? 1 : 0;
    for (const MsgField& member : nested.fields) {
      total = saturating_add(total, min_size_bytes(member));
    }
    min_size_cache_.emplace(field.type, total);
    return total;
  }

  // ROS gives an empty message one uint8 member on the wire
  // (structure_needs_at_least_one_member); it is read but not printed.
  Status read_empty_struct() {
    uint64_t ignored = 0;
    return reader_.read_uint(1, &ignored) ? Status::ok() : ended();
  }

  void begin_line(size_t indent) {
    if (muted_) return;
    if (pending_dash_) {
      out_->append(indent - 2, ' ').append("- ");
      pending_dash_ = false;
    } else {
      out_->append(indent, ' ');
    }
  }

  void line(size_t indent, const std::string& text) {
    begin_line(indent);
    if (!muted_) out_->append(text).append("\n");
  }

  Status print_struct_fields(const MsgDefinition& def, size_t indent) {
    for (const MsgField& field : def.fields) {
      PathScope scope(&path_, field.name);
      Status status = print_field(field, indent);
      if (!status.is_ok()) return status;
    }
    return Status::ok();
  }

  Status print_field(const MsgField& field, size_t indent) {
    if (field.is_array) return print_elements(field, field.array_size, indent);
    if (!field.is_sequence) return print_single(field, indent);
    uint64_t count = 0;
    if (!reader_.read_uint(4, &count)) return ended();
    if (field.sequence_bound != 0 && count > field.sequence_bound) {
      return fail("sequence " + path_ + " has " + std::to_string(count) +
                  " elements, more than its bound " + std::to_string(field.sequence_bound));
    }
    return print_elements(field, count, indent);
  }

  Status print_single(const MsgField& field, size_t indent) {
    if (find_primitive(field.type) != nullptr) {
      std::string text;
      Status status = read_primitive(field, &text);
      if (status.is_ok()) line(indent, field.name + ": " + text);
      return status;
    }
    const MsgDefinition& nested = *registry_.find(field.type);
    if (nested.fields.empty()) {
      line(indent, field.name + ": {}");
      return read_empty_struct();
    }
    line(indent, field.name + ":");
    return print_struct_fields(nested, indent + 2);
  }

  // Elements of T[N] or T[]: PyYAML's block style, the "- " at the key's own indent.
  Status print_elements(const MsgField& field, uint64_t count, size_t indent) {
    const uint64_t element_bytes = min_element_size_bytes(field);
    if (count > reader_.remaining() / element_bytes) {
      if (field.is_array) return ended();
      return fail("sequence " + path_ + " claims " + std::to_string(count) +
                  " elements, more than the " + std::to_string(reader_.remaining()) +
                  " bytes left can hold");
    }
    if (count == 0) {
      line(indent, field.name + ": []");
      return Status::ok();
    }
    line(indent, field.name + ":");
    const uint64_t limit = options_.max_array_elements;
    const uint64_t shown = limit == 0 ? count : std::min(count, limit);
    Status status = print_items(field, 0, shown, indent);
    if (!status.is_ok() || shown == count) return status;
    status = skip_items(field, shown, count, indent);
    if (status.is_ok()) line(indent, "- '... (" + std::to_string(count - shown) + " more)'");
    return status;
  }

  Status print_items(const MsgField& field, uint64_t begin, uint64_t end, size_t indent) {
    for (uint64_t i = begin; i < end; ++i) {
      PathScope scope(&path_, "[" + std::to_string(i) + "]");
      Status status = print_item(field, indent);
      if (!status.is_ok()) return status;
    }
    return Status::ok();
  }

  // Elements past the print limit are still walked, so a short payload is still an error and
  // the fields after the array are read from the right place.
  Status skip_items(const MsgField& field, uint64_t begin, uint64_t end, size_t indent) {
    const PrimitiveInfo* info = find_primitive(field.type);
    if (info == nullptr || !is_fixed_size(*info)) {
      ++muted_;
      Status status = print_items(field, begin, end, indent);
      --muted_;
      return status;
    }
    // Fixed-size primitives are contiguous after the first one's alignment: skip in one step.
    const uint64_t fit =
        reader_.align(info->size_bytes) ? reader_.remaining() / info->size_bytes : 0;
    if (fit < end - begin) {
      PathScope scope(&path_, "[" + std::to_string(begin + fit) + "]");
      return ended();
    }
    reader_.skip((end - begin) * info->size_bytes);
    return Status::ok();
  }

  Status print_item(const MsgField& field, size_t indent) {
    if (find_primitive(field.type) != nullptr) {
      std::string text;
      Status status = read_primitive(field, &text);
      if (status.is_ok()) line(indent, "- " + text);
      return status;
    }
    const MsgDefinition& nested = *registry_.find(field.type);
    if (nested.fields.empty()) {
      line(indent, "- {}");
      return read_empty_struct();
    }
    pending_dash_ = !muted_;
    return print_struct_fields(nested, indent + 2);
  }

  Status read_primitive(const MsgField& field, std::string* text) {
    const PrimitiveInfo& info = *find_primitive(field.type);
    if (info.kind == Primitive::kString) return read_string(field, text);
    if (info.kind == Primitive::kWString) {
      return fail("field " + path_ + ": wstring is not supported (its CDR form differs between "
                  "Fast CDR versions)");
    }
    uint64_t raw = 0;
    if (!reader_.read_uint(info.size_bytes, &raw)) return ended();
    *text = fixed_primitive_text(info.kind, raw);
    return Status::ok();
  }

  // uint32 length counting the NUL, the bytes, the NUL. A length of 0 (no NUL) is taken as an
  // empty string, as Fast CDR does.
  Status read_string(const MsgField& field, std::string* text) {
    uint64_t length = 0;
    const uint8_t* bytes = nullptr;
    if (!reader_.read_uint(4, &length) || !reader_.read_bytes(length, &bytes)) return ended();
    std::string_view value(reinterpret_cast<const char*>(bytes), length);
    if (!value.empty() && value.back() == '\0') value.remove_suffix(1);
    if (field.string_bound != 0 && value.size() > field.string_bound) {
      return fail("string " + path_ + " has " + std::to_string(value.size()) +
                  " bytes, more than its bound " + std::to_string(field.string_bound));
    }
    *text = quote_string(value);
    return Status::ok();
  }

  const MsgSchemaRegistry& registry_;
  const MsgDefinition& root_;
  CdrReader reader_;
  const PrintOptions& options_;
  std::string* out_;
  std::string path_;
  std::set<std::string> checked_;
  std::map<std::string, uint64_t> min_size_cache_;  // memo: type graphs may share deep subtrees
  int muted_ = 0;
  bool pending_dash_ = false;
};

// The 4-byte encapsulation header: 00 00 = CDR big endian, 00 01 = CDR little endian.
Status read_encapsulation(const uint8_t* data, size_t size, bool* big_endian) {
  if (data == nullptr || size < 4) {
    return Status::error("payload of " + std::to_string(size) +
                         " bytes is shorter than the 4-byte CDR encapsulation header");
  }
  if (data[0] == 0 && (data[1] == 0 || data[1] == 1)) {
    *big_endian = data[1] == 0;
    return Status::ok();
  }
  static constexpr char kHex[] = "0123456789abcdef";
  const std::string id = {kHex[data[0] >> 4], kHex[data[0] & 0xf], ' ', kHex[data[1] >> 4],
                          kHex[data[1] & 0xf]};
  return Status::error("unsupported CDR encapsulation " + id +
                       ": only plain CDR (00 00 big endian, 00 01 little endian) is decoded, "
                       "which is what ROS 2 sends; 00 02/00 03 are parameter lists, 00 06 and "
                       "above XCDR2");
}

}  // namespace

bool is_primitive_msg_type(std::string_view type_name) {
  return find_primitive(type_name) != nullptr;
}

Status cdr_to_yaml(const MsgSchemaRegistry& registry, std::string_view full_type,
                   const uint8_t* data, size_t size, const PrintOptions& options,
                   std::string* out) {
  if (out == nullptr) return Status::error("cdr_to_yaml: no output string");
  out->clear();
  const MsgDefinition* root = registry.find(full_type);
  if (root == nullptr) return Status::error("unknown message type " + std::string(full_type));
  bool big_endian = false;
  Status status = read_encapsulation(data, size, &big_endian);
  if (!status.is_ok()) return status;
  YamlDecoder decoder(registry, *root, CdrReader(data + 4, size - 4, big_endian), options, out);
  return decoder.run();
}

}  // namespace endoscan::core
