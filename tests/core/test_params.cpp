// Tests for params: ROS 2 parameter YAML (node_name: ros__parameters: ...), split per node,
// and declared parameters with description, default and range. Every start-up error is one
// line "<file>: <key>: <reason>".

#include "endoscan/core/params.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace endoscan::core {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test for parameter files, removed afterwards.
class ParamsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("endoscan_params_test_" + std::to_string(::getpid()) + "_" +
            std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  // The parameters of `node` from one file.
  Params load_one(const std::string& text, const std::string& node = "talker") {
    return ParameterFiles::load({write("params.yaml", text)}).for_node(node);
  }

  fs::path dir_;
};

// The ParameterError message of `action`, or "" (and a test failure) if it did not throw one.
std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ParameterError& error) {
    std::string message = error.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
    return message;
  } catch (const std::exception& error) {
    ADD_FAILURE() << "threw a non-ParameterError: " << error.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

const ParamDescription* find_declaration(const Params& params, const std::string& key) {
  for (const auto& declaration : params.declarations()) {
    if (declaration.key == key) return &declaration;
  }
  return nullptr;
}

// ---------------------------------------------------------------- loading files

TEST_F(ParamsTest, NestedKeysFlattenWithDots) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 100\n"
      "    scan:\n"
      "      step_mm: 0.5\n"
      "      raster:\n"
      "        lines: 12\n");
  EXPECT_TRUE(params.has_value("rate_hz"));
  EXPECT_TRUE(params.has_value("scan.step_mm"));
  EXPECT_TRUE(params.has_value("scan.raster.lines"));
  EXPECT_FALSE(params.has_value("scan")) << "a map is not itself a parameter";
  EXPECT_FALSE(params.has_value("scan.raster"));
  EXPECT_DOUBLE_EQ(params.declare("scan.step_mm", 1.0, "step"), 0.5);
  EXPECT_EQ(params.declare("scan.raster.lines", 3, "lines"), 12);
  EXPECT_EQ(params.declare("rate_hz", std::int64_t{1}, "rate"), 100);
  EXPECT_NO_THROW(params.check_all_declared());
}

TEST_F(ParamsTest, NodeKeysMayBeNameSlashNameOrWildcard) {
  const std::string path = write("params.yaml",
                                 "/**:\n"
                                 "  ros__parameters:\n"
                                 "    everyone: 1\n"
                                 "/talker:\n"
                                 "  ros__parameters:\n"
                                 "    slash: 2\n"
                                 "talker:\n"
                                 "  ros__parameters:\n"
                                 "    plain: 3\n"
                                 "listener:\n"
                                 "  ros__parameters:\n"
                                 "    theirs: 4\n");
  const ParameterFiles files = ParameterFiles::load({path});
  const Params talker = files.for_node("talker");
  EXPECT_EQ(talker.declare("everyone", 0, ""), 1);
  EXPECT_EQ(talker.declare("slash", 0, ""), 2);
  EXPECT_EQ(talker.declare("plain", 0, ""), 3);
  EXPECT_FALSE(talker.has_value("theirs")) << "another node's parameter leaked in";
  EXPECT_NO_THROW(talker.check_all_declared());

  const Params listener = files.for_node("listener");
  EXPECT_EQ(listener.declare("everyone", 0, ""), 1);
  EXPECT_EQ(listener.declare("theirs", 0, ""), 4);
  EXPECT_FALSE(listener.has_value("slash"));
  EXPECT_FALSE(listener.has_value("plain"));

  // A node with no section of its own still gets the wildcard's values.
  const Params other = files.for_node("other");
  EXPECT_EQ(other.declare("everyone", 0, ""), 1);
  EXPECT_FALSE(other.has_value("plain"));
}

TEST_F(ParamsTest, LaterFilesOverrideEarlierOnes) {
  const std::string base = write("base.yaml",
                                 "talker:\n"
                                 "  ros__parameters:\n"
                                 "    rate_hz: 10.0\n"
                                 "    text: base\n");
  const std::string site = write("site.yaml",
                                 "/**:\n"
                                 "  ros__parameters:\n"
                                 "    rate_hz: 25.0\n");
  const Params params = ParameterFiles::load({base, site}).for_node("talker");
  EXPECT_DOUBLE_EQ(params.declare("rate_hz", 1.0, "rate"), 25.0);
  EXPECT_EQ(params.declare("text", "default", "text"), "base");
  const ParamDescription* rate = find_declaration(params, "rate_hz");
  ASSERT_NE(rate, nullptr);
  EXPECT_EQ(rate->source, site) << "the source must name the file the value came from";
  const ParamDescription* text = find_declaration(params, "text");
  ASSERT_NE(text, nullptr);
  EXPECT_EQ(text->source, base);

  // And the other way round.
  const Params reversed = ParameterFiles::load({site, base}).for_node("talker");
  EXPECT_DOUBLE_EQ(reversed.declare("rate_hz", 1.0, "rate"), 10.0);
}

TEST_F(ParamsTest, NoFilesMeansDefaults) {
  const Params params = ParameterFiles::load({}).for_node("anything");
  EXPECT_EQ(params.node_name(), "anything");
  EXPECT_DOUBLE_EQ(params.declare("rate_hz", 12.5, "rate"), 12.5);
  EXPECT_EQ(params.declare("name", "x", "name"), "x");
  EXPECT_TRUE(params.declare("flag", true, "flag"));
  EXPECT_NO_THROW(params.check_all_declared());
}

TEST_F(ParamsTest, MalformedYamlNamesFileAndLine) {
  const std::string path = write("bad.yaml",
                                 "talker:\n"
                                 "  ros__parameters:\n"
                                 "    rate_hz: [1, 2\n"
                                 "    text: x\n");
  const std::string message = error_of([&] { ParameterFiles::load({path}); });
  EXPECT_TRUE(contains(message, path)) << message;
  // yaml-cpp reports the flow sequence's end where it gave up: line 3 or 4, never line 0.
  EXPECT_TRUE(contains(message, path + ":3:") || contains(message, path + ":4:")) << message;
  EXPECT_TRUE(contains(message, "malformed YAML")) << message;

  const std::string illegal = write("illegal.yaml",
                                    "talker:\n"
                                    "  ros__parameters:\n"
                                    "    a: b: c\n");
  const std::string message2 = error_of([&] { ParameterFiles::load({illegal}); });
  EXPECT_TRUE(contains(message2, illegal + ":3:")) << message2;
}

TEST_F(ParamsTest, UnreadableFileIsNamed) {
  const std::string missing = (dir_ / "does_not_exist.yaml").string();
  const std::string message = error_of([&] { ParameterFiles::load({missing}); });
  EXPECT_TRUE(contains(message, missing)) << message;
  EXPECT_TRUE(contains(message, "cannot read")) << message;
}

TEST_F(ParamsTest, MissingRosParametersIsAnError) {
  const std::string path = write("params.yaml",
                                 "talker:\n"
                                 "  rate_hz: 10\n");
  const std::string message = error_of([&] { ParameterFiles::load({path}); });
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "talker")) << message;
  EXPECT_TRUE(contains(message, "ros__parameters")) << message;
}

TEST_F(ParamsTest, NodeSectionThatIsNotAMapIsAParameterError) {
  // "talker: 5" or "talker: [..]" instead of a map: the same one-line error, not a YAML
  // exception from deep inside the parser.
  for (const std::string body : {"talker: 5\n", "talker: [1, 2]\n", "talker: ~\n",
                                 "talker:\n  ros__parameters: 7\n"}) {
    const std::string path = write("params.yaml", body);
    const std::string message = error_of([&] { ParameterFiles::load({path}); });
    EXPECT_TRUE(contains(message, path)) << body << " -> " << message;
    EXPECT_TRUE(contains(message, "talker")) << body << " -> " << message;
    EXPECT_TRUE(contains(message, "ros__parameters")) << body << " -> " << message;
  }
}

TEST_F(ParamsTest, TopLevelNotAMapIsAnError) {
  for (const std::string body : {"", "- a\n- b\n", "just text\n"}) {
    const std::string path = write("params.yaml", body);
    const std::string message = error_of([&] { ParameterFiles::load({path}); });
    EXPECT_TRUE(contains(message, path)) << "'" << body << "' -> " << message;
  }
}

TEST_F(ParamsTest, FileWithoutSectionForTheNodeIsAnError) {
  const std::string path = write("params.yaml",
                                 "talkr:\n"
                                 "  ros__parameters:\n"
                                 "    rate_hz: 10.0\n");
  const ParameterFiles files = ParameterFiles::load({path});
  const std::string message = error_of([&] { files.for_node("talker"); });
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "talker")) << message;
  EXPECT_TRUE(contains(message, "no section")) << message;
  EXPECT_TRUE(contains(message, "talkr")) << "should list the sections it has: " << message;
}

TEST_F(ParamsTest, NullValueIsAnError) {
  const std::string path = write("params.yaml",
                                 "talker:\n"
                                 "  ros__parameters:\n"
                                 "    scan:\n"
                                 "      step_mm:\n");
  const std::string message = error_of([&] { ParameterFiles::load({path}); });
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "scan.step_mm")) << message;
  EXPECT_TRUE(contains(message, "no value")) << message;
}

// ---------------------------------------------------------------- declaring

TEST_F(ParamsTest, IntegerIsAcceptedForDouble) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 100\n"
      "    gain: -3\n");
  EXPECT_DOUBLE_EQ(params.declare("rate_hz", 1.0, "rate"), 100.0);
  EXPECT_DOUBLE_EQ(params.declare("gain", 1.0, "gain"), -3.0);
}

TEST_F(ParamsTest, DoubleIsNotAcceptedForInteger) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    lines: 1.5\n"
      "    count: 2.0\n");
  const std::string message = error_of([&] { params.declare("lines", 3, "lines"); });
  EXPECT_TRUE(contains(message, "params.yaml")) << message;
  EXPECT_TRUE(contains(message, "lines")) << message;
  EXPECT_TRUE(contains(message, "integer")) << message;
  // As in ROS 2, 2.0 is a double, not an integer.
  error_of([&] { params.declare("count", std::int64_t{3}, "count"); });
}

TEST_F(ParamsTest, WrongTypeNamesFileKeyAndReason) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: fast\n"
      "    lines: many\n"
      "    enabled: maybe\n"
      "    quoted_number: \"100\"\n"
      "    gains: 3.0\n"
      "    weights: [1.0, heavy]\n"
      "    names: plain\n"
      "    frame: [a, b]\n");
  const std::string file = (dir_ / "params.yaml").string();
  struct Case {
    std::function<void()> declare;
    std::string key;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {[&] { params.declare("rate_hz", 1.0, ""); }, "rate_hz", "expected a number"},
      {[&] { params.declare("lines", 1, ""); }, "lines", "expected an integer"},
      {[&] { params.declare("enabled", false, ""); }, "enabled", "expected true or false"},
      {[&] { params.declare("quoted_number", 1.0, ""); }, "quoted_number", "expected a number"},
      {[&] { params.declare("gains", std::vector<double>{1.0}, ""); }, "gains",
       "expected a list of numbers"},
      {[&] { params.declare("weights", std::vector<double>{1.0}, ""); }, "weights",
       "expected a list of numbers"},
      {[&] { params.declare("names", std::vector<std::string>{"a"}, ""); }, "names",
       "expected a list of strings"},
      {[&] { params.declare("frame", "camera", ""); }, "frame", "expected a string"},
  };
  for (const auto& c : cases) {
    const std::string message = error_of(c.declare);
    EXPECT_EQ(message.rfind(file + ": " + c.key + ": ", 0), 0U)
        << "expected '<file>: <key>: <reason>', got: " << message;
    EXPECT_TRUE(contains(message, c.reason)) << message;
  }
}

TEST_F(ParamsTest, OutOfRangeNamesFileKeyAndReason) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 500.0\n"
      "    lines: -2\n"
      "    weights: [0.5, 1.5]\n"
      "    big: 3000000000\n");
  const std::string file = (dir_ / "params.yaml").string();

  const std::string above = error_of([&] { params.declare("rate_hz", 10.0, "", Range{1.0, 100.0}); });
  EXPECT_EQ(above.rfind(file + ": rate_hz: ", 0), 0U) << above;
  EXPECT_TRUE(contains(above, "500")) << above;
  EXPECT_TRUE(contains(above, "maximum 100")) << above;

  const std::string below = error_of([&] { params.declare("lines", 1, "", Range{0.0, {}}); });
  EXPECT_EQ(below.rfind(file + ": lines: ", 0), 0U) << below;
  EXPECT_TRUE(contains(below, "-2")) << below;
  EXPECT_TRUE(contains(below, "minimum 0")) << below;

  const std::string element =
      error_of([&] { params.declare("weights", std::vector<double>{}, "", Range{0.0, 1.0}); });
  EXPECT_EQ(element.rfind(file + ": weights: ", 0), 0U) << element;
  EXPECT_TRUE(contains(element, "1.5")) << element;

  // An int parameter cannot hold 3e9 even without a declared range.
  const std::string overflow = error_of([&] { params.declare("big", 1, ""); });
  EXPECT_EQ(overflow.rfind(file + ": big: ", 0), 0U) << overflow;
  // ... but a 64-bit one can.
  EXPECT_EQ(params.declare("big", std::int64_t{1}, ""), 3000000000LL);
}

TEST_F(ParamsTest, RangeBoundsAreInclusive) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    low: 1.0\n"
      "    high: 100\n");
  EXPECT_DOUBLE_EQ(params.declare("low", 5.0, "", Range{1.0, 100.0}), 1.0);
  EXPECT_DOUBLE_EQ(params.declare("high", 5.0, "", Range{1.0, 100.0}), 100.0);
}

TEST_F(ParamsTest, OutOfRangeDefaultIsAnErrorToo) {
  // A component bug, but it must still stop start-up rather than run with a bad value.
  const Params params = ParameterFiles::load({}).for_node("talker");
  const std::string message = error_of([&] { params.declare("rate_hz", 0.0, "", Range{1.0, {}}); });
  EXPECT_TRUE(contains(message, "rate_hz")) << message;
  EXPECT_TRUE(contains(message, "talker")) << message;
}

TEST_F(ParamsTest, StringChoices) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    pattern: raster\n"
      "    backend: sgm\n");
  EXPECT_EQ(params.declare("pattern", "spiral", "", {"raster", "spiral"}), "raster");
  const std::string message =
      error_of([&] { params.declare("backend", "elas", "", {"elas", "sgbm"}); });
  EXPECT_TRUE(contains(message, "params.yaml: backend: ")) << message;
  EXPECT_TRUE(contains(message, "'sgm'")) << message;
  EXPECT_TRUE(contains(message, "elas, sgbm")) << "should list the choices: " << message;
}

TEST_F(ParamsTest, ListsOfNumbersAndStrings) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    k: [1, 2.5, -3]\n"
      "    frames: [camera, PSM1_base]\n");
  EXPECT_EQ(params.declare("k", std::vector<double>{}, ""), (std::vector<double>{1.0, 2.5, -3.0}));
  EXPECT_EQ(params.declare("frames", std::vector<std::string>{}, ""),
            (std::vector<std::string>{"camera", "PSM1_base"}));
}

TEST_F(ParamsTest, UnknownKeyIsRejectedByCheckAllDeclared) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 10.0\n"
      "    rate_hzz: 20.0\n");
  params.declare("rate_hz", 1.0, "rate");
  const std::string file = (dir_ / "params.yaml").string();
  const std::string message = error_of([&] { params.check_all_declared(); });
  EXPECT_EQ(message.rfind(file + ": rate_hzz: ", 0), 0U) << message;
  EXPECT_TRUE(contains(message, "unknown parameter")) << message;
  EXPECT_TRUE(contains(message, "talker")) << message;
  EXPECT_TRUE(contains(message, "rate_hz")) << "should list the known keys: " << message;
}

TEST_F(ParamsTest, UnknownKeyInWildcardSectionIsRejectedToo) {
  const Params params = load_one(
      "/**:\n"
      "  ros__parameters:\n"
      "    typo_everywhere: 1\n");
  error_of([&] { params.check_all_declared(); });
}

TEST_F(ParamsTest, CommandLineOverridesViaSet) {
  Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 10.0\n"
      "    text: from file\n");
  params.set("rate_hz", "42", "command line");
  params.set("enabled", "true", "command line");
  params.set("k", "[1.0, 2.0]", "command line");
  EXPECT_DOUBLE_EQ(params.declare("rate_hz", 1.0, ""), 42.0);
  EXPECT_TRUE(params.declare("enabled", false, ""));
  EXPECT_EQ(params.declare("k", std::vector<double>{}, ""), (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(params.declare("text", "", ""), "from file");
  const ParamDescription* rate = find_declaration(params, "rate_hz");
  ASSERT_NE(rate, nullptr);
  EXPECT_EQ(rate->source, "command line");

  // A bad -p value is reported against the command line, not the file.
  params.set("rate_hz", "1000", "command line");
  const std::string message = error_of([&] { params.declare("rate_hz", 1.0, "", Range{0.0, 100.0}); });
  EXPECT_EQ(message.rfind("command line: rate_hz: ", 0), 0U) << message;

  // -p for an undeclared key is an unknown parameter.
  params.set("nonsense", "1", "command line");
  const std::string unknown = error_of([&] { params.check_all_declared(); });
  EXPECT_EQ(unknown.rfind("command line: nonsense: ", 0), 0U) << unknown;
}

TEST_F(ParamsTest, SetRejectsMalformedYamlValue) {
  Params params = ParameterFiles::load({}).for_node("talker");
  const std::string message = error_of([&] { params.set("k", "[1, 2", "command line"); });
  EXPECT_EQ(message.rfind("command line: k: ", 0), 0U) << message;
}

TEST_F(ParamsTest, DeclarationsRecordDescriptionDefaultRangeAndSource) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    rate_hz: 25\n");
  const std::string file = (dir_ / "params.yaml").string();
  params.declare("rate_hz", 10.0, "Publication rate", Range{1.0, 100.0});
  params.declare("lines", 4, "Raster lines", Range{1.0, {}});
  params.declare("pattern", "raster", "Scan pattern", {"raster", "spiral"});
  params.declare("enabled", true, "Run at all");

  ASSERT_EQ(params.declarations().size(), 4U);
  const ParamDescription* rate = find_declaration(params, "rate_hz");
  ASSERT_NE(rate, nullptr);
  EXPECT_EQ(rate->type, "double");
  EXPECT_EQ(rate->default_value, "10");
  EXPECT_EQ(rate->value, "25");
  EXPECT_EQ(rate->description, "Publication rate");
  EXPECT_EQ(rate->constraint, "[1, 100]");
  EXPECT_EQ(rate->source, file);

  const ParamDescription* lines = find_declaration(params, "lines");
  ASSERT_NE(lines, nullptr);
  EXPECT_EQ(lines->type, "integer");
  EXPECT_EQ(lines->default_value, "4");
  EXPECT_EQ(lines->value, "4");
  EXPECT_EQ(lines->description, "Raster lines");
  // An int parameter is also bounded by int's own range, so either spelling is right.
  EXPECT_TRUE(lines->constraint == ">= 1" || lines->constraint.rfind("[1, ", 0) == 0)
      << lines->constraint;
  EXPECT_EQ(lines->source, "default");

  const ParamDescription* pattern = find_declaration(params, "pattern");
  ASSERT_NE(pattern, nullptr);
  EXPECT_EQ(pattern->type, "string");
  EXPECT_EQ(pattern->default_value, "raster");
  EXPECT_EQ(pattern->description, "Scan pattern");
  EXPECT_TRUE(contains(pattern->constraint, "raster")) << pattern->constraint;
  EXPECT_TRUE(contains(pattern->constraint, "spiral")) << pattern->constraint;

  const ParamDescription* enabled = find_declaration(params, "enabled");
  ASSERT_NE(enabled, nullptr);
  EXPECT_EQ(enabled->type, "bool");
  EXPECT_EQ(enabled->default_value, "true");
  EXPECT_EQ(enabled->description, "Run at all");
}

TEST_F(ParamsTest, DeclaringTwiceKeepsOneDeclaration) {
  const Params params = ParameterFiles::load({}).for_node("talker");
  params.declare("rate_hz", 10.0, "first");
  params.declare("rate_hz", 10.0, "second");
  ASSERT_EQ(params.declarations().size(), 1U);
  EXPECT_EQ(params.declarations().front().description, "second");
}

TEST_F(ParamsTest, BoolSpellings) {
  const Params params = load_one(
      "talker:\n"
      "  ros__parameters:\n"
      "    a: true\n"
      "    b: False\n"
      "    c: 1\n");
  EXPECT_TRUE(params.declare("a", false, ""));
  EXPECT_FALSE(params.declare("b", true, ""));
  error_of([&] { params.declare("c", false, ""); });
}

}  // namespace
}  // namespace endoscan::core
