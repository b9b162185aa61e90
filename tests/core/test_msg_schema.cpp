// Tests for msg_schema: .msg parsing, the rosbag2 ros2msg schema text, and CDR -> YAML.
// Payloads are built by hand here (no Fast DDS), byte for byte as rmw_fastrtps lays them out.

#include "endoscan/core/msg_schema.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace endoscan::core {
namespace {

const std::string kSeparator(80, '=');

// Plain XCDR1 writer: encapsulation header, then each value aligned to its size relative to
// the byte after the header. Writes bytes by shifting, so it is right on any host.
class CdrWriter {
 public:
  explicit CdrWriter(bool big_endian = false)
      : big_endian_(big_endian), bytes_{0, static_cast<uint8_t>(big_endian ? 0 : 1), 0, 0} {}

  template <typename T>
  CdrWriter& put(T value) {
    uint64_t bits = 0;
    if constexpr (sizeof(T) == 1) bits = static_cast<uint8_t>(value);
    if constexpr (sizeof(T) == 2) { uint16_t b; std::memcpy(&b, &value, 2); bits = b; }
    if constexpr (sizeof(T) == 4) { uint32_t b; std::memcpy(&b, &value, 4); bits = b; }
    if constexpr (sizeof(T) == 8) std::memcpy(&bits, &value, 8);
    while ((bytes_.size() - 4) % sizeof(T) != 0) bytes_.push_back(0);
    for (size_t i = 0; i < sizeof(T); ++i) {
      const size_t shift = 8 * (big_endian_ ? sizeof(T) - 1 - i : i);
      bytes_.push_back(static_cast<uint8_t>(bits >> shift));
    }
    return *this;
  }

  CdrWriter& str(const std::string& text) {
    put<uint32_t>(static_cast<uint32_t>(text.size() + 1));
    bytes_.insert(bytes_.end(), text.begin(), text.end());
    bytes_.push_back(0);
    return *this;
  }

  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  bool big_endian_;
  std::vector<uint8_t> bytes_;
};

// The geometry/std/sensor definitions the decoding tests use, as plain text (not the
// embedded ones, so these tests do not depend on what idl/ holds).
MsgSchemaRegistry make_test_registry() {
  MsgSchemaRegistry registry;
  const std::vector<std::pair<std::string, std::string>> defs = {
      {"builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"},
      {"std_msgs/msg/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"},
      {"std_msgs/msg/Empty", ""},
      {"geometry_msgs/msg/Point", "float64 x\nfloat64 y\nfloat64 z\n"},
      {"geometry_msgs/msg/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"},
      {"geometry_msgs/msg/Pose", "Point position\nQuaternion orientation\n"},
      {"geometry_msgs/msg/PoseStamped", "std_msgs/Header header\nPose pose\n"},
      {"sensor_msgs/msg/Image",
       "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
       "uint8 is_bigendian\nuint32 step\nuint8[] data\n"},
      {"sensor_msgs/msg/PointField",
       "uint8 FLOAT32 = 7\nstring name\nuint32 offset\nuint8 datatype\nuint32 count\n"},
      {"sensor_msgs/msg/PointCloud2",
       "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n"
       "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n"},
  };
  for (const auto& [type, text] : defs) {
    const Status status = registry.add(type, text);
    EXPECT_TRUE(status.is_ok()) << status.message();
  }
  return registry;
}

Status decode(const MsgSchemaRegistry& registry, const std::string& type,
              const std::vector<uint8_t>& bytes, std::string* yaml, PrintOptions options = {}) {
  return cdr_to_yaml(registry, type, bytes.data(), bytes.size(), options, yaml);
}

void put_header(CdrWriter* w, int32_t sec, uint32_t nanosec, const std::string& frame_id) {
  w->put<int32_t>(sec).put<uint32_t>(nanosec).str(frame_id);
}

std::vector<uint8_t> pose_stamped_payload(bool big_endian) {
  CdrWriter w(big_endian);
  put_header(&w, 1, 2, "PSM1_base");
  for (double v : {1.0, -2.5, 0.1, 0.0, 0.0, 0.0, 1.0}) w.put<double>(v);
  return w.bytes();
}

const char* const kPoseStampedYaml =
    "header:\n"
    "  stamp:\n"
    "    sec: 1\n"
    "    nanosec: 2\n"
    "  frame_id: 'PSM1_base'\n"
    "pose:\n"
    "  position:\n"
    "    x: 1.0\n"
    "    y: -2.5\n"
    "    z: 0.1\n"
    "  orientation:\n"
    "    x: 0.0\n"
    "    y: 0.0\n"
    "    z: 0.0\n"
    "    w: 1.0\n";

std::vector<uint8_t> image_payload(uint32_t data_count_bytes) {
  CdrWriter w;
  put_header(&w, 5, 6, "cam");
  w.put<uint32_t>(2).put<uint32_t>(3).str("rgb8").put<uint8_t>(0).put<uint32_t>(9);
  w.put<uint32_t>(data_count_bytes);
  for (uint32_t i = 0; i < data_count_bytes; ++i) w.put<uint8_t>(static_cast<uint8_t>(i * 10));
  return w.bytes();
}

std::vector<uint8_t> point_cloud_payload() {
  CdrWriter w;
  put_header(&w, 0, 0, "map");
  w.put<uint32_t>(1).put<uint32_t>(2).put<uint32_t>(2);
  w.str("x").put<uint32_t>(0).put<uint8_t>(7).put<uint32_t>(1);
  w.str("y").put<uint32_t>(4).put<uint8_t>(7).put<uint32_t>(1);
  w.put<uint8_t>(0).put<uint32_t>(8).put<uint32_t>(16);
  w.put<uint32_t>(0).put<uint8_t>(1);
  return w.bytes();
}

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(MsgSchemaParse, FieldsConstantsBoundsAndComments) {
  MsgSchemaRegistry registry;
  const std::string text =
      "# a comment line\n"
      "\n"
      "Header header            # bare Header is std_msgs\n"
      "uint8 MODE_A=1\n"
      "uint8 MODE_B = 2   # spaced constant with a comment\n"
      "string GREETING = \"hi # not a comment\"\n"
      "int32 count 42           # default value, ignored\n"
      "string<=8 short_name\n"
      "float64[3] xyz\n"
      "float64[] values\n"
      "int16[<=4] few\n"
      "string<=5[<=3] tags\n"
      "Point here\n"
      "geometry_msgs/Pose pose\n"
      "geometry_msgs/msg/Quaternion q\r\n";
  const Status status = registry.add("test_msgs/Sample", text);
  ASSERT_TRUE(status.is_ok()) << status.message();
  const MsgDefinition* def = registry.find("test_msgs/msg/Sample");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->full_type, "test_msgs/msg/Sample");
  EXPECT_EQ(def->text, text);

  ASSERT_EQ(def->constants.size(), 3u);
  EXPECT_EQ(def->constants[0].type, "uint8");
  EXPECT_EQ(def->constants[0].name, "MODE_A");
  EXPECT_EQ(def->constants[0].value, "1");
  EXPECT_EQ(def->constants[1].value, "2");
  EXPECT_EQ(def->constants[2].value, "hi # not a comment");

  const std::vector<MsgField>& f = def->fields;
  ASSERT_EQ(f.size(), 10u);
  EXPECT_EQ(f[0].name, "header");
  EXPECT_EQ(f[0].type, "std_msgs/msg/Header");
  EXPECT_EQ(f[1].type, "int32");
  EXPECT_EQ(f[1].name, "count");
  EXPECT_EQ(f[2].type, "string");
  EXPECT_EQ(f[2].string_bound, 8u);
  EXPECT_TRUE(f[3].is_array);
  EXPECT_FALSE(f[3].is_sequence);
  EXPECT_EQ(f[3].array_size, 3u);
  EXPECT_TRUE(f[4].is_sequence);
  EXPECT_EQ(f[4].sequence_bound, 0u);
  EXPECT_TRUE(f[5].is_sequence);
  EXPECT_EQ(f[5].sequence_bound, 4u);
  EXPECT_EQ(f[5].type, "int16");
  EXPECT_EQ(f[6].string_bound, 5u);
  EXPECT_EQ(f[6].sequence_bound, 3u);
  EXPECT_EQ(f[7].type, "test_msgs/msg/Point");
  EXPECT_EQ(f[8].type, "geometry_msgs/msg/Pose");
  EXPECT_EQ(f[9].type, "geometry_msgs/msg/Quaternion");
  EXPECT_EQ(f[9].name, "q");
}

TEST(MsgSchemaParse, ErrorsNameTypeLineAndReason) {
  MsgSchemaRegistry registry;
  Status status = registry.add("test_msgs/msg/Bad", "int32 ok\n\nflaot64 x\n");
  ASSERT_FALSE(status.is_ok());
  const std::string& m = status.message();
  EXPECT_NE(m.find("test_msgs/msg/Bad"), std::string::npos) << m;
  EXPECT_NE(m.find("line 3"), std::string::npos) << m;
  EXPECT_NE(m.find("flaot64"), std::string::npos) << m;
  EXPECT_EQ(registry.find("test_msgs/msg/Bad"), nullptr);  // nothing added on error

  const char* const bad_lines[] = {
      "float64[0] zero_size\n", "float64[x] bad_size\n", "int32\n",
      "int32 a\nint32 a\n",      "int32[] LIST=1\n",      "int32 1abc\n",
      "bad/type/name/x y\n",     "int32 x-y\n",           "uint8<=3 not_a_string\n",
      "string NAME =\n",
  };
  for (const char* line : bad_lines) {
    EXPECT_FALSE(registry.add("test_msgs/Bad", line).is_ok()) << line;
  }
  EXPECT_FALSE(registry.add("NoPackage", "int32 x\n").is_ok());
}

TEST(MsgSchemaParse, FindAcceptsBothSpellingsAndTypesAreSorted) {
  const MsgSchemaRegistry registry = make_test_registry();
  EXPECT_NE(registry.find("geometry_msgs/Pose"), nullptr);
  EXPECT_NE(registry.find("geometry_msgs/msg/Pose"), nullptr);
  EXPECT_EQ(registry.find("geometry_msgs/msg/Nope"), nullptr);
  EXPECT_EQ(registry.find("Pose"), nullptr);
  const std::vector<std::string> types = registry.types();
  ASSERT_EQ(types.size(), 10u);
  EXPECT_EQ(types.front(), "builtin_interfaces/msg/Time");
  EXPECT_TRUE(std::is_sorted(types.begin(), types.end()));
}

// ---------------------------------------------------------------------------------------------
// MCAP schema text

TEST(MsgSchemaMcapSchema, PoseStampedDepthFirstEachDependencyOnce) {
  MsgSchemaRegistry registry = make_test_registry();
  const std::optional<std::string> text = registry.mcap_schema_text("geometry_msgs/PoseStamped");
  ASSERT_TRUE(text.has_value());
  const std::string expected =
      "std_msgs/Header header\nPose pose\n"
      "\n" + kSeparator + "\nMSG: std_msgs/Header\n"
      "builtin_interfaces/Time stamp\nstring frame_id\n"
      "\n" + kSeparator + "\nMSG: builtin_interfaces/Time\n"
      "int32 sec\nuint32 nanosec\n"
      "\n" + kSeparator + "\nMSG: geometry_msgs/Pose\n"
      "Point position\nQuaternion orientation\n"
      "\n" + kSeparator + "\nMSG: geometry_msgs/Point\n"
      "float64 x\nfloat64 y\nfloat64 z\n"
      "\n" + kSeparator + "\nMSG: geometry_msgs/Quaternion\n"
      "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
  EXPECT_EQ(*text, expected);
}

TEST(MsgSchemaMcapSchema, SharedDependenciesAppearOnce) {
  MsgSchemaRegistry registry = make_test_registry();
  ASSERT_TRUE(registry.add("test_msgs/Pair",
                           "geometry_msgs/PoseStamped a\ngeometry_msgs/PoseStamped[] b\n"
                           "std_msgs/Header header\ngeometry_msgs/Point p")
                  .is_ok());
  const std::string text = *registry.mcap_schema_text("test_msgs/msg/Pair");
  // A text without a final newline still leaves each separator on its own line.
  EXPECT_EQ(text.find("\n" + kSeparator + "\nMSG: geometry_msgs/PoseStamped\n"),
            std::string("geometry_msgs/PoseStamped a\ngeometry_msgs/PoseStamped[] b\n"
                        "std_msgs/Header header\ngeometry_msgs/Point p").size());
  for (const char* dep : {"geometry_msgs/PoseStamped", "std_msgs/Header", "geometry_msgs/Point",
                          "builtin_interfaces/Time"}) {
    const std::string line = "\nMSG: " + std::string(dep) + "\n";
    const size_t first = text.find(line);
    ASSERT_NE(first, std::string::npos) << dep;
    EXPECT_EQ(text.find(line, first + 1), std::string::npos) << dep << " appears twice";
  }
}

TEST(MsgSchemaMcapSchema, UnknownTypeOrDependencyGivesNullopt) {
  MsgSchemaRegistry registry = make_test_registry();
  EXPECT_FALSE(registry.mcap_schema_text("nope_msgs/msg/Nope").has_value());
  ASSERT_TRUE(registry.add("test_msgs/Dangling", "geometry_msgs/Pose a\nMissing b\n").is_ok());
  EXPECT_FALSE(registry.mcap_schema_text("test_msgs/Dangling").has_value());
}

TEST(MsgSchemaMcapSchema, AddMcapSchemaRoundTrips) {
  const MsgSchemaRegistry source = make_test_registry();
  const std::string schema = *source.mcap_schema_text("sensor_msgs/msg/PointCloud2");
  MsgSchemaRegistry loaded;
  const Status status = loaded.add_mcap_schema("sensor_msgs/msg/PointCloud2", schema);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(loaded.types().size(), 4u);  // PointCloud2, Header, Time, PointField
  for (const std::string& type : loaded.types()) {
    EXPECT_EQ(loaded.find(type)->text, source.find(type)->text) << type;
  }
  EXPECT_EQ(*loaded.mcap_schema_text("sensor_msgs/msg/PointCloud2"), schema);
  EXPECT_FALSE(loaded.add_mcap_schema("a/B", "int32 x\n" + kSeparator + "\nIDL: a/C\n").is_ok());
}

// ---------------------------------------------------------------------------------------------
// CDR -> YAML

TEST(MsgSchemaCdrYaml, PoseStampedLittleEndianWithPaddingAfterString) {
  const MsgSchemaRegistry registry = make_test_registry();
  const std::vector<uint8_t> bytes = pose_stamped_payload(false);
  // sec, nanosec (0..7), length 10 (8..11), "PSM1_base\0" (12..21), 2 padding bytes so the
  // first float64 starts at 24, then 7 float64: 4 + 24 + 56.
  ASSERT_EQ(bytes.size(), 84u);
  EXPECT_EQ(bytes[4 + 8], 10u);
  EXPECT_EQ(bytes[4 + 22], 0u);
  EXPECT_EQ(bytes[4 + 23], 0u);
  EXPECT_EQ(bytes[4 + 24 + 6], 0xf0u);  // 1.0 = 00 .. f0 3f, little endian
  std::string yaml;
  const Status status = decode(registry, "geometry_msgs/msg/PoseStamped", bytes, &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(yaml, kPoseStampedYaml);
}

TEST(MsgSchemaCdrYaml, PoseStampedBigEndian) {
  const MsgSchemaRegistry registry = make_test_registry();
  const std::vector<uint8_t> bytes = pose_stamped_payload(true);
  ASSERT_EQ(bytes[1], 0u);
  EXPECT_EQ(bytes[4 + 24], 0x3fu);  // 1.0 = 3f f0 00 .., big endian
  std::string yaml;
  const Status status = decode(registry, "geometry_msgs/PoseStamped", bytes, &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(yaml, kPoseStampedYaml);
}

TEST(MsgSchemaCdrYaml, ImageSequenceAsDashLinesTruncatedAfterLimit) {
  const MsgSchemaRegistry registry = make_test_registry();
  const std::vector<uint8_t> bytes = image_payload(20);
  ASSERT_EQ(bytes.size(), 4u + 44 + 20);  // step at 36, count at 40, data at 44
  std::string yaml;
  const Status status = decode(registry, "sensor_msgs/msg/Image", bytes, &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  std::string expected =
      "header:\n  stamp:\n    sec: 5\n    nanosec: 6\n  frame_id: 'cam'\n"
      "height: 2\nwidth: 3\nencoding: 'rgb8'\nis_bigendian: 0\nstep: 9\ndata:\n";
  for (int i = 0; i < 16; ++i) expected += "- " + std::to_string(i * 10) + "\n";
  expected += "- '... (4 more)'\n";
  EXPECT_EQ(yaml, expected);

  PrintOptions unlimited;
  unlimited.max_array_elements = 0;
  ASSERT_TRUE(decode(registry, "sensor_msgs/msg/Image", bytes, &yaml, unlimited).is_ok());
  EXPECT_NE(yaml.find("- 190\n"), std::string::npos);
  EXPECT_EQ(yaml.find("more)"), std::string::npos);
}

TEST(MsgSchemaCdrYaml, EmptySequenceIsBrackets) {
  const MsgSchemaRegistry registry = make_test_registry();
  std::string yaml;
  ASSERT_TRUE(decode(registry, "sensor_msgs/msg/Image", image_payload(0), &yaml).is_ok());
  EXPECT_NE(yaml.find("\ndata: []\n"), std::string::npos) << yaml;
}

TEST(MsgSchemaCdrYaml, SequenceOfStructsLikeRos2TopicEcho) {
  const MsgSchemaRegistry registry = make_test_registry();
  std::string yaml;
  const Status status =
      decode(registry, "sensor_msgs/msg/PointCloud2", point_cloud_payload(), &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  const std::string expected =
      "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: 'map'\n"
      "height: 1\nwidth: 2\nfields:\n"
      "- name: 'x'\n  offset: 0\n  datatype: 7\n  count: 1\n"
      "- name: 'y'\n  offset: 4\n  datatype: 7\n  count: 1\n"
      "is_bigendian: false\npoint_step: 8\nrow_step: 16\ndata: []\nis_dense: true\n";
  EXPECT_EQ(yaml, expected);
}

TEST(MsgSchemaCdrYaml, NestedStructsInSequenceItemsIndent) {
  MsgSchemaRegistry registry = make_test_registry();
  ASSERT_TRUE(registry.add("nav_msgs/Path", "std_msgs/Header header\n"
                                            "geometry_msgs/PoseStamped[] poses\n").is_ok());
  CdrWriter w;
  put_header(&w, 0, 0, "");
  w.put<uint32_t>(1);
  put_header(&w, 3, 4, "f");
  for (double v : {1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0}) w.put<double>(v);
  std::string yaml;
  const Status status = decode(registry, "nav_msgs/msg/Path", w.bytes(), &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(yaml.substr(0, yaml.find("    orientation")),
            "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\nposes:\n"
            "- header:\n    stamp:\n      sec: 3\n      nanosec: 4\n    frame_id: 'f'\n"
            "  pose:\n    position:\n      x: 1.0\n      y: 2.0\n      z: 3.0\n");
}

TEST(MsgSchemaCdrYaml, ScalarFormatting) {
  MsgSchemaRegistry registry;
  ASSERT_TRUE(registry.add("test_msgs/Scalars",
                           "float64 big\nfloat64 tiny\nfloat64 inf\nfloat64 nan\nfloat32 f\n"
                           "int8 i8\nint64 i64\nuint64 u64\nbool b\nstring s\nstring ctl\n"
                           "float64[2] fixed\n").is_ok());
  CdrWriter w;
  w.put<double>(1e20).put<double>(1e-5).put<double>(-HUGE_VAL).put<double>(NAN);
  w.put<float>(0.1f).put<int8_t>(-5).put<int64_t>(INT64_MIN).put<uint64_t>(UINT64_MAX);
  w.put<uint8_t>(1).str("it's").str("a\nb").put<double>(0.5).put<double>(2.0);
  std::string yaml;
  const Status status = decode(registry, "test_msgs/msg/Scalars", w.bytes(), &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(yaml,
            "big: 1.0e+20\ntiny: 1.0e-05\ninf: -.inf\nnan: .nan\nf: 0.1\ni8: -5\n"
            "i64: -9223372036854775808\nu64: 18446744073709551615\nb: true\n"
            "s: 'it''s'\nctl: \"a\\x0ab\"\nfixed:\n- 0.5\n- 2.0\n");
}

TEST(MsgSchemaCdrYaml, EmptyMessageHasOneByteOnTheWire) {
  const MsgSchemaRegistry registry = make_test_registry();
  std::string yaml;
  ASSERT_TRUE(decode(registry, "std_msgs/msg/Empty", {0, 1, 0, 0, 0}, &yaml).is_ok());
  EXPECT_EQ(yaml, "{}\n");
  EXPECT_FALSE(decode(registry, "std_msgs/msg/Empty", {0, 1, 0, 0}, &yaml).is_ok());
}

TEST(MsgSchemaCdrYaml, TruncationNamesTheFieldPath) {
  const MsgSchemaRegistry registry = make_test_registry();
  std::vector<uint8_t> bytes = pose_stamped_payload(false);
  bytes.pop_back();
  std::string yaml;
  const Status status = decode(registry, "geometry_msgs/msg/PoseStamped", bytes, &yaml);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("data ended inside pose.orientation.w"), std::string::npos)
      << status.message();

  // A byte sequence whose count no longer fits is caught at the count, naming the field.
  std::vector<uint8_t> image = image_payload(20);
  image.resize(image.size() - 3);
  const Status image_status = decode(registry, "sensor_msgs/msg/Image", image, &yaml);
  ASSERT_FALSE(image_status.is_ok());
  EXPECT_NE(image_status.message().find("data claims 20 elements"), std::string::npos)
      << image_status.message();

  // fields[0] complete, fields[1] cut before its offset: body is 55 of 85 bytes.
  const std::vector<uint8_t> cloud = point_cloud_payload();
  ASSERT_EQ(cloud.size(), 4u + 85);
  const std::vector<uint8_t> cut(cloud.begin(), cloud.begin() + 4 + 55);
  const Status cloud_status = decode(registry, "sensor_msgs/msg/PointCloud2", cut, &yaml);
  ASSERT_FALSE(cloud_status.is_ok());
  EXPECT_NE(cloud_status.message().find("data ended inside fields[1].offset"), std::string::npos)
      << cloud_status.message();
}

// Elements past the print limit are skipped, not printed, but still bounds-checked: float64[]
// of 3 passes the count check (25 bytes left incl. padding) and runs out in the skipped part.
TEST(MsgSchemaCdrYaml, TruncationInsideTheUnprintedPartOfAnArray) {
  MsgSchemaRegistry registry;
  ASSERT_TRUE(registry.add("test_msgs/Values", "float64[] values\n").is_ok());
  CdrWriter w;
  w.put<uint32_t>(3).put<double>(1.0).put<double>(2.0).put<double>(3.0);
  std::vector<uint8_t> bytes = w.bytes();
  ASSERT_EQ(bytes.size(), 4u + 32);  // count, 4 padding bytes, 3 float64
  PrintOptions one;
  one.max_array_elements = 1;
  std::string yaml;
  ASSERT_TRUE(decode(registry, "test_msgs/Values", bytes, &yaml, one).is_ok());
  EXPECT_EQ(yaml, "values:\n- 1.0\n- '... (2 more)'\n");
  bytes.resize(4 + 29);
  const Status status = decode(registry, "test_msgs/Values", bytes, &yaml, one);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("data ended inside values[2]"), std::string::npos)
      << status.message();
}

// Every strict prefix of a valid payload is an error, and decoding reads nothing past it: each
// prefix is copied into a heap block of exactly its size, so ASan sees any overread.
TEST(MsgSchemaCdrYaml, EveryTruncationIsAnErrorNeverACrash) {
  const MsgSchemaRegistry registry = make_test_registry();
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> payloads = {
      {"geometry_msgs/msg/PoseStamped", pose_stamped_payload(false)},
      {"geometry_msgs/msg/PoseStamped", pose_stamped_payload(true)},
      {"sensor_msgs/msg/Image", image_payload(20)},
      {"sensor_msgs/msg/PointCloud2", point_cloud_payload()},
  };
  for (const auto& [type, full] : payloads) {
    std::string yaml;
    ASSERT_TRUE(decode(registry, type, full, &yaml).is_ok()) << type;
    for (size_t size = 0; size < full.size(); ++size) {
      std::unique_ptr<uint8_t[]> block(new uint8_t[size == 0 ? 1 : size]);
      std::memcpy(block.get(), full.data(), size);
      const Status status =
          cdr_to_yaml(registry, type, block.get(), size, PrintOptions{}, &yaml);
      EXPECT_FALSE(status.is_ok()) << type << " cut to " << size << " bytes";
    }
  }
}

TEST(MsgSchemaCdrYaml, HugeSequenceCountRejectedBeforeAllocating) {
  const MsgSchemaRegistry registry = make_test_registry();
  std::vector<uint8_t> bytes = image_payload(4);
  bytes[4 + 40] = 0xf0;  // data count 0xfffffff0, little endian
  bytes[4 + 41] = bytes[4 + 42] = bytes[4 + 43] = 0xff;
  std::string yaml;
  const Status status = decode(registry, "sensor_msgs/msg/Image", bytes, &yaml);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("4294967280"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("data"), std::string::npos) << status.message();

  // Structs: PointCloud2.fields with a count that only a 1-byte element could fit.
  std::vector<uint8_t> cloud = point_cloud_payload();
  cloud[4 + 24] = 30;  // fields count; each PointField needs at least 13 bytes
  EXPECT_FALSE(decode(registry, "sensor_msgs/msg/PointCloud2", cloud, &yaml).is_ok());
}

TEST(MsgSchemaCdrYaml, BoundsAreEnforced) {
  MsgSchemaRegistry registry;
  ASSERT_TRUE(registry.add("test_msgs/Bounded", "int16[<=2] few\nstring<=3 s\n").is_ok());
  CdrWriter over_bound;
  over_bound.put<uint32_t>(3).put<int16_t>(1).put<int16_t>(2).put<int16_t>(3).str("ab");
  std::string yaml;
  EXPECT_FALSE(decode(registry, "test_msgs/Bounded", over_bound.bytes(), &yaml).is_ok());
  CdrWriter long_string;
  long_string.put<uint32_t>(1).put<int16_t>(1).str("abcd");
  EXPECT_FALSE(decode(registry, "test_msgs/Bounded", long_string.bytes(), &yaml).is_ok());
  CdrWriter fine;
  fine.put<uint32_t>(2).put<int16_t>(-1).put<int16_t>(2).str("abc");
  ASSERT_TRUE(decode(registry, "test_msgs/Bounded", fine.bytes(), &yaml).is_ok());
  EXPECT_EQ(yaml, "few:\n- -1\n- 2\ns: 'abc'\n");
}

TEST(MsgSchemaCdrYaml, UnknownTypesAndBadHeadersAreNamed) {
  MsgSchemaRegistry registry = make_test_registry();
  std::string yaml;
  Status status = decode(registry, "nope_msgs/msg/Nope", pose_stamped_payload(false), &yaml);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("nope_msgs/msg/Nope"), std::string::npos);

  ASSERT_TRUE(registry.add("test_msgs/Dangling", "int32 a\nMissing b\n").is_ok());
  status = decode(registry, "test_msgs/Dangling", {0, 1, 0, 0, 1, 0, 0, 0}, &yaml);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("test_msgs/msg/Missing"), std::string::npos) << status.message();

  ASSERT_TRUE(registry.add("test_msgs/Loop", "Loop[] children\n").is_ok());
  EXPECT_FALSE(decode(registry, "test_msgs/Loop", {0, 1, 0, 0, 0, 0, 0, 0}, &yaml).is_ok());

  std::vector<uint8_t> xcdr2 = pose_stamped_payload(false);
  xcdr2[1] = 0x07;
  status = decode(registry, "geometry_msgs/msg/PoseStamped", xcdr2, &yaml);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("00 07"), std::string::npos) << status.message();
  EXPECT_FALSE(cdr_to_yaml(registry, "geometry_msgs/msg/PoseStamped", nullptr, 0, {}, &yaml)
                   .is_ok());
}

// Random corruption of valid payloads: any result is fine as long as nothing is read out of
// bounds (run under ASan/UBSan) and errors come back as Status.
TEST(MsgSchemaCdrYaml, CorruptedPayloadsNeverCrash) {
  const MsgSchemaRegistry registry = make_test_registry();
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> payloads = {
      {"geometry_msgs/msg/PoseStamped", pose_stamped_payload(false)},
      {"sensor_msgs/msg/Image", image_payload(20)},
      {"sensor_msgs/msg/PointCloud2", point_cloud_payload()},
  };
  std::mt19937 random(12345);
  std::string yaml;
  for (int round = 0; round < 3000; ++round) {
    const auto& [type, original] = payloads[static_cast<size_t>(round) % payloads.size()];
    std::vector<uint8_t> bytes = original;
    for (int flips = 1 + static_cast<int>(random() % 4); flips > 0; --flips) {
      bytes[2 + random() % (bytes.size() - 2)] = static_cast<uint8_t>(random());
    }
    bytes.resize(4 + random() % (bytes.size() - 3));
    std::unique_ptr<uint8_t[]> block(new uint8_t[bytes.size()]);
    std::memcpy(block.get(), bytes.data(), bytes.size());
    (void)cdr_to_yaml(registry, type, block.get(), bytes.size(), PrintOptions{}, &yaml).is_ok();
  }
}

// ---------------------------------------------------------------------------------------------
// Embedded definitions (idl/<pkg>/msg/*.msg)

TEST(MsgSchemaBuiltin, KnowsTheProjectTypesAndTheirSchemas) {
  const MsgSchemaRegistry& builtin = MsgSchemaRegistry::builtin();
  if (kEmbeddedMsgDefCount == 0) GTEST_SKIP() << "no idl/*/msg/*.msg embedded in this build";
  EXPECT_TRUE(builtin.load_errors().empty()) << builtin.load_errors().front();
  EXPECT_EQ(builtin.types().size(), kEmbeddedMsgDefCount);
  for (const char* type : {"geometry_msgs/msg/PoseStamped", "sensor_msgs/msg/Image",
                           "sensor_msgs/msg/PointCloud2"}) {
    ASSERT_NE(builtin.find(type), nullptr) << type;
    const std::optional<std::string> schema = builtin.mcap_schema_text(type);
    ASSERT_TRUE(schema.has_value()) << type;
    EXPECT_EQ(schema->rfind(builtin.find(type)->text, 0), 0u) << type;
    EXPECT_NE(schema->find(kSeparator + "\nMSG: std_msgs/Header\n"), std::string::npos);
    EXPECT_NE(schema->find(kSeparator + "\nMSG: builtin_interfaces/Time\n"), std::string::npos);
  }
  const std::string cloud_schema = *builtin.mcap_schema_text("sensor_msgs/msg/PointCloud2");
  EXPECT_NE(cloud_schema.find("MSG: sensor_msgs/PointField\n"), std::string::npos);
  for (const std::string& type : builtin.types()) {
    EXPECT_TRUE(builtin.mcap_schema_text(type).has_value()) << type << ": unknown dependency";
  }
}

TEST(MsgSchemaBuiltin, DecodesAPoseStampedWithTheEmbeddedDefinitions) {
  const MsgSchemaRegistry& builtin = MsgSchemaRegistry::builtin();
  if (builtin.find("geometry_msgs/msg/PoseStamped") == nullptr) GTEST_SKIP();
  std::string yaml;
  const Status status = decode(builtin, "geometry_msgs/msg/PoseStamped",
                               pose_stamped_payload(false), &yaml);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(yaml, kPoseStampedYaml);
}

}  // namespace
}  // namespace endoscan::core
