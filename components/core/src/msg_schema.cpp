/// @file msg_schema.cpp
/// .msg parsing, the registry, and the rosbag2 `ros2msg` schema text. CDR decoding is in
/// cdr_yaml.cpp.

#include "endoscan/core/msg_schema.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <utility>

namespace endoscan::core {
namespace {

constexpr std::string_view kHeaderFullType = "std_msgs/msg/Header";
constexpr size_t kSeparatorWidth = 80;  // rosbag2's "====...": exactly 80 '='

std::string_view trim(std::string_view text) {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

bool is_identifier_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}

// ROS names start with a letter; rosidl is stricter about case, but a decoder should not be.
bool is_identifier(std::string_view text) {
  if (text.empty() || std::isalpha(static_cast<unsigned char>(text.front())) == 0) return false;
  return std::all_of(text.begin(), text.end(), is_identifier_char);
}

// A positive decimal that fits in uint32 (array sizes and bounds; 0 would make a type that
// occupies no bytes, which nothing in ROS uses and which would let a decoder loop for free).
std::optional<uint32_t> parse_positive_u32(std::string_view text) {
  if (text.empty() || text.size() > 10) return std::nullopt;
  uint64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<uint64_t>(c - '0');
  }
  if (value == 0 || value > UINT32_MAX) return std::nullopt;
  return static_cast<uint32_t>(value);
}

// Splits "T[]", "T[N]", "T[<=N]" into the base "T" and the field's array flags.
std::string parse_array_suffix(std::string_view* type_token, MsgField* field) {
  if (type_token->empty() || type_token->back() != ']') return {};
  const size_t open = type_token->rfind('[');
  if (open == std::string_view::npos) return "unbalanced ']' in type";
  const std::string_view inside = type_token->substr(open + 1, type_token->size() - open - 2);
  *type_token = type_token->substr(0, open);
  if (inside.empty()) {
    field->is_sequence = true;
    return {};
  }
  const bool bounded = inside.substr(0, 2) == "<=";
  const auto size = parse_positive_u32(bounded ? inside.substr(2) : inside);
  if (!size) return "bad array size '" + std::string(inside) + "' (want N >= 1 or <=N)";
  field->is_sequence = bounded;
  field->is_array = !bounded;
  (bounded ? field->sequence_bound : field->array_size) = *size;
  return {};
}

// "string<=N" / "wstring<=N": the bound goes into string_bound.
std::string parse_string_bound(std::string_view* base, MsgField* field) {
  const size_t mark = base->find("<=");
  if (mark == std::string_view::npos) return {};
  const std::string_view head = base->substr(0, mark);
  if (head != "string" && head != "wstring") return "only string and wstring take a <=N bound";
  const auto bound = parse_positive_u32(base->substr(mark + 2));
  if (!bound) return "bad string bound in '" + std::string(*base) + "'";
  field->string_bound = *bound;
  *base = head;
  return {};
}

// Nested type names: "pkg/Type" and "pkg/msg/Type" as written, bare "Type" in `package`,
// bare "Header" in std_msgs (the one alias ROS 2 kept from ROS 1).
std::string resolve_nested_type(std::string_view base, std::string_view package,
                                std::string* full_type) {
  if (base == "Header") {
    *full_type = std::string(kHeaderFullType);
    return {};
  }
  if (base.find('/') == std::string_view::npos) {
    if (std::isupper(static_cast<unsigned char>(base.front())) == 0 || !is_identifier(base)) {
      return "unknown type '" + std::string(base) + "'";
    }
    *full_type = std::string(package) + "/msg/" + std::string(base);
    return {};
  }
  const auto canonical = canonical_msg_type(base);
  if (!canonical) return "bad type name '" + std::string(base) + "'";
  *full_type = *canonical;
  return {};
}

std::string parse_type(std::string_view token, std::string_view package, MsgField* field) {
  std::string error = parse_array_suffix(&token, field);
  if (error.empty()) error = parse_string_bound(&token, field);
  if (!error.empty()) return error;
  if (token.empty()) return "missing type";
  if (is_primitive_msg_type(token)) {
    field->type = std::string(token);
    return {};
  }
  if (field->string_bound != 0) return "bound on non-string type";
  return resolve_nested_type(token, package, &field->type);
}

// A string constant's value may be quoted, and then may contain '#'; anything else ends at '#'.
std::string constant_value(std::string_view type, std::string_view text) {
  text = trim(text);
  if (type == "string" && !text.empty() && (text.front() == '"' || text.front() == '\'')) {
    const size_t close = text.find(text.front(), 1);
    if (close != std::string_view::npos) return std::string(text.substr(1, close - 1));
  }
  return std::string(trim(text.substr(0, text.find('#'))));
}

std::string add_constant(const MsgField& type, std::string_view name, std::string_view value_text,
                         MsgDefinition* def) {
  if (!is_primitive_msg_type(type.type) || type.is_array || type.is_sequence) {
    return "constant '" + std::string(name) + "' must have a primitive, non-array type";
  }
  MsgConstant constant{type.type, std::string(name), constant_value(type.type, value_text)};
  if (constant.value.empty()) return "constant '" + std::string(name) + "' has no value";
  def->constants.push_back(std::move(constant));
  return {};
}

bool name_taken(const MsgDefinition& def, std::string_view name) {
  const auto same = [&](const auto& item) { return item.name == name; };
  return std::any_of(def.fields.begin(), def.fields.end(), same) ||
         std::any_of(def.constants.begin(), def.constants.end(), same);
}

// What follows the type: the name, then '=' and a value (a constant), or nothing, a comment,
// or a default value after whitespace (a field; decoding needs no defaults).
std::string parse_declaration(MsgField field, std::string_view rest, MsgDefinition* def) {
  const size_t name_end =
      std::find_if_not(rest.begin(), rest.end(), is_identifier_char) - rest.begin();
  const std::string_view name = rest.substr(0, name_end);
  const std::string_view after = rest.substr(name_end);
  const std::string_view after_trimmed = trim(after);
  const bool ends_cleanly = after.empty() || after.front() == '#' ||
                            std::isspace(static_cast<unsigned char>(after.front())) != 0;
  const bool is_constant = !after_trimmed.empty() && after_trimmed.front() == '=';
  if (!is_identifier(name) || !(ends_cleanly || is_constant)) {
    return "bad name '" + std::string(rest) + "'";
  }
  if (name_taken(*def, name)) return "duplicate name '" + std::string(name) + "'";
  if (is_constant) return add_constant(field, name, after_trimmed.substr(1), def);
  field.name = std::string(name);
  def->fields.push_back(std::move(field));
  return {};
}

// One non-blank, non-comment line: `type name [default]` or `type NAME=value`.
std::string parse_line(std::string_view line, std::string_view package, MsgDefinition* def) {
  const size_t type_end = line.find_first_of(" \t");
  if (type_end == std::string_view::npos) return "missing name after the type";
  MsgField field;
  std::string error = parse_type(line.substr(0, type_end), package, &field);
  if (!error.empty()) return error;
  return parse_declaration(std::move(field), trim(line.substr(type_end)), def);
}

Status parse_msg(const std::string& full_type, const std::string& text, MsgDefinition* def) {
  const std::string_view package = std::string_view(full_type).substr(0, full_type.find('/'));
  std::string_view remaining = text;
  for (size_t line_number = 1; !remaining.empty(); ++line_number) {
    const size_t eol = std::min(remaining.find('\n'), remaining.size());
    const std::string_view line = trim(remaining.substr(0, eol));
    remaining.remove_prefix(std::min(eol + 1, remaining.size()));
    if (line.empty() || line.front() == '#') continue;
    const std::string error = parse_line(line, package, def);
    if (!error.empty()) {
      return Status::error(full_type + " line " + std::to_string(line_number) + ": " + error +
                           " in '" + std::string(line) + "'");
    }
  }
  return Status::ok();
}

// "pkg/msg/Type" -> "pkg/Type", the spelling rosbag2 puts after "MSG: ".
std::string short_type_name(const std::string& full_type) {
  const size_t first = full_type.find('/');
  const size_t last = full_type.rfind('/');
  return full_type.substr(0, first) + full_type.substr(last);
}

bool is_nested(const MsgField& field) { return field.type.find('/') != std::string::npos; }

bool append_dependencies(const MsgSchemaRegistry& registry, const MsgDefinition& def,
                         std::set<std::string>* seen, std::string* out) {
  for (const MsgField& field : def.fields) {
    if (!is_nested(field) || !seen->insert(field.type).second) continue;
    const MsgDefinition* dep = registry.find(field.type);
    if (dep == nullptr) return false;
    out->append("\n").append(kSeparatorWidth, '=').append("\nMSG: ");
    out->append(short_type_name(dep->full_type)).append("\n").append(dep->text);
    if (!append_dependencies(registry, *dep, seen, out)) return false;
  }
  return true;
}

bool is_separator_line(std::string_view line) {
  return line.size() >= 3 && line.find_first_not_of('=') == std::string_view::npos;
}

struct SchemaSection {
  std::string type;
  std::string text;
};

// The text of one section, without the "\n" that the writer put before the next separator.
std::string section_text(std::string_view schema, size_t begin, size_t end) {
  std::string_view text = schema.substr(begin, end - begin);
  if (!text.empty() && text.back() == '\n') text.remove_suffix(1);
  return std::string(text);
}

// Splits a ros2msg schema at each separator line that is followed by "MSG: pkg/Type".
Status split_schema(const std::string& root_type, std::string_view schema,
                    std::vector<SchemaSection>* sections) {
  sections->push_back({root_type, {}});
  size_t section_begin = 0;
  for (size_t pos = 0; pos < schema.size();) {
    const size_t eol = std::min(schema.find('\n', pos), schema.size());
    const size_t next = std::min(eol + 1, schema.size());
    const size_t next_eol = std::min(schema.find('\n', next), schema.size());
    const std::string_view name_line = schema.substr(next, next_eol - next);
    if (!is_separator_line(schema.substr(pos, eol - pos))) {
      pos = next;
      continue;
    }
    if (name_line.substr(0, 5) != "MSG: ") {
      return Status::error("schema of " + root_type + ": section '" + std::string(name_line) +
                           "' is not a .msg section (only ros2msg is supported)");
    }
    sections->back().text = section_text(schema, section_begin, pos);
    sections->push_back({std::string(trim(name_line.substr(5))), {}});
    section_begin = pos = std::min(next_eol + 1, schema.size());
  }
  sections->back().text = std::string(schema.substr(section_begin));
  return Status::ok();
}

}  // namespace

std::optional<std::string> canonical_msg_type(std::string_view type_name) {
  const size_t first = type_name.find('/');
  const size_t last = type_name.rfind('/');
  if (first == std::string_view::npos) return std::nullopt;
  const std::string_view package = type_name.substr(0, first);
  const std::string_view name = type_name.substr(last + 1);
  const std::string_view middle =
      first == last ? std::string_view("msg") : type_name.substr(first + 1, last - first - 1);
  if (!is_identifier(package) || !is_identifier(middle) || !is_identifier(name)) {
    return std::nullopt;
  }
  return std::string(package) + "/" + std::string(middle) + "/" + std::string(name);
}

const MsgSchemaRegistry& MsgSchemaRegistry::builtin() {
  // Built once, on first use, so programs that never print messages pay nothing.
  static const MsgSchemaRegistry registry = [] {
    MsgSchemaRegistry loaded;
    for (size_t i = 0; i < kEmbeddedMsgDefCount; ++i) {
      const Status status = loaded.add(kEmbeddedMsgDefs[i].full_type, kEmbeddedMsgDefs[i].text);
      if (!status.is_ok()) loaded.load_errors_.push_back(status.message());
    }
    return loaded;
  }();
  return registry;
}

Status MsgSchemaRegistry::add(const std::string& full_type, const std::string& msg_text) {
  const auto canonical = canonical_msg_type(full_type);
  if (!canonical) {
    return Status::error("bad message type name '" + full_type + "' (want pkg/msg/Type)");
  }
  MsgDefinition def;
  def.full_type = *canonical;
  def.text = msg_text;
  Status status = parse_msg(def.full_type, msg_text, &def);
  if (!status.is_ok()) return status;
  definitions_[def.full_type] = std::move(def);
  return Status::ok();
}

Status MsgSchemaRegistry::add_mcap_schema(const std::string& root_type,
                                          std::string_view schema_text) {
  std::vector<SchemaSection> sections;
  Status status = split_schema(root_type, schema_text, &sections);
  for (size_t i = 0; status.is_ok() && i < sections.size(); ++i) {
    status = add(sections[i].type, sections[i].text);
  }
  return status;
}

const MsgDefinition* MsgSchemaRegistry::find(std::string_view full_type) const {
  auto it = definitions_.find(full_type);
  if (it != definitions_.end()) return &it->second;
  const auto canonical = canonical_msg_type(full_type);
  if (!canonical) return nullptr;
  it = definitions_.find(*canonical);
  return it == definitions_.end() ? nullptr : &it->second;
}

std::optional<std::string> MsgSchemaRegistry::mcap_schema_text(std::string_view full_type) const {
  const MsgDefinition* root = find(full_type);
  if (root == nullptr) return std::nullopt;
  std::string text = root->text;
  std::set<std::string> seen{root->full_type};
  if (!append_dependencies(*this, *root, &seen, &text)) return std::nullopt;
  return text;
}

std::vector<std::string> MsgSchemaRegistry::types() const {
  std::vector<std::string> names;
  names.reserve(definitions_.size());
  for (const auto& entry : definitions_) names.push_back(entry.first);
  return names;
}

}  // namespace endoscan::core
