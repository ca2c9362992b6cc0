#include "common/yaml_fields.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/yaml_document.h"
#include "tests/common/input_errors.h"

namespace traytwin::yaml {
namespace {

struct Inner {
  double length = 0.030;  // metres
  int count = 3;
  std::optional<double> gap;  // empty: auto
  std::optional<int> points = 7;
  void Fields(FieldVisitor& v) {
    v.Number("length_mm", &length, Unit::kMm, {1, 100}, "a length");
    v.Integer("count", &count, {0, 10}, "a count");
    v.AutoNumber("gap_mm", &gap, Unit::kMm, {0.1, 10}, "a derived length");
    v.AutoInteger("points", &points, {1, 100}, "a derived count");
  }
};

enum class Shape { kRound, kSquare };

struct Outer {
  double angle = 0.5;  // radians
  bool on = true;
  std::string name = "tray";
  Shape shape = Shape::kRound;
  Eigen::Vector3d colour{0.1, 0.2, 0.3};
  std::vector<Cell> cells;
  Inner inner;
  void Fields(FieldVisitor& v) {
    v.Number("angle_deg", &angle, Unit::kDeg, {-90, 90}, "an angle");
    v.Flag("on", &on, "a switch");
    v.Text("name", &name, "a name");
    v.Enum("shape", &shape, {"round", "square"}, "a shape");
    v.Vector3("colour", &colour, Unit::kNone, {0, 1}, "a colour");
    v.CellList("cells", &cells, "some cells");
    v.Section(
        "inner", [this](FieldVisitor& f) { inner.Fields(f); }, "nested");
  }
};

Outer Load(const std::string& text) {
  Outer o;
  LoadText(text, "test.yaml", [&o](FieldVisitor& v) { o.Fields(v); });
  return o;
}

// The message of the InputError that loading `text` throws.
std::string ErrorOf(const std::string& text) {
  try {
    Load(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(YamlFields, ConvertsFileUnitsToSi) {
  const Outer o = Load("angle_deg: 45\ninner:\n  length_mm: 12.5\n");
  EXPECT_NEAR(o.angle, 0.7853981633974483, 1e-15);
  EXPECT_DOUBLE_EQ(o.inner.length, 0.0125);
  EXPECT_EQ(o.inner.count, 3);  // absent keys keep their default
}

TEST(YamlFields, ReadsEveryKind) {
  const Outer o =
      Load("on: false\nname: abc\nshape: square\ncolour: [1, 0.5, 0]\ncells: [[1, 2], [3, 4]]\n");
  EXPECT_FALSE(o.on);
  EXPECT_EQ(o.name, "abc");
  EXPECT_EQ(o.shape, Shape::kSquare);
  EXPECT_EQ(o.colour, Eigen::Vector3d(1, 0.5, 0));
  ASSERT_EQ(o.cells.size(), 2u);
  EXPECT_EQ(o.cells[1], (Cell{3, 4}));
}

TEST(YamlFields, UnknownKeyNamesFileLineAndKnownKeys) {
  EXPECT_TRUE(std::regex_search(
      ErrorOf("angle_deg: 1\ninner:\n  lenght_mm: 3\n"),
      std::regex(
          R"(^test\.yaml:3: inner\.lenght_mm: unknown key \(known keys here: length_mm, count, gap_mm, points\))")))
      << ErrorOf("angle_deg: 1\ninner:\n  lenght_mm: 3\n");
}

TEST(YamlFields, WrongTypeNamesTheKey) {
  EXPECT_TRUE(
      std::regex_search(ErrorOf("on: true\nangle_deg: steep\n"),
                        std::regex(R"(^test\.yaml:2: angle_deg: expected a number, got 'steep')")));
  EXPECT_TRUE(
      std::regex_search(ErrorOf("inner:\n  count: 2.5\n"),
                        std::regex(R"(test\.yaml:2: inner\.count: expected a whole number)")));
  EXPECT_TRUE(std::regex_search(ErrorOf("shape: hexagon\n"),
                                std::regex(R"(shape: 'hexagon' is not one of: round, square)")));
  EXPECT_TRUE(std::regex_search(ErrorOf("colour: [1, 2]\n"),
                                std::regex(R"(colour: expected a list of 3 numbers)")));
  EXPECT_TRUE(std::regex_search(ErrorOf("inner: 5\n"), std::regex(R"(inner: expected a map)")));
  EXPECT_TRUE(
      std::regex_search(ErrorOf("angle_deg: .nan\n"), std::regex(R"(expected a finite number)")));
}

TEST(YamlFields, OutOfRangeGivesTheAllowedRangeInFileUnits) {
  EXPECT_TRUE(std::regex_search(
      ErrorOf("angle_deg: 95\n"),
      std::regex(R"(^test\.yaml:1: angle_deg: 95 is out of range; allowed \[-90, 90\] deg$)")))
      << ErrorOf("angle_deg: 95\n");
  EXPECT_TRUE(std::regex_search(ErrorOf("colour: [0, 1.5, 0]\n"),
                                std::regex(R"(colour: 1\.5 is out of range; allowed \[0, 1\])")));
}

TEST(YamlFields, SyntaxErrorAndMissingFileAreInputErrors) {
  EXPECT_TRUE(
      std::regex_search(ErrorOf("a: [1, 2\n"), std::regex(R"(test\.yaml:\d+: YAML syntax error)")));
  Outer o;
  EXPECT_THROW(LoadFile("/nonexistent/scene.yaml", [&o](FieldVisitor& v) { o.Fields(v); }),
               InputError);
}

TEST(YamlFields, SaveThenLoadRoundTrips) {
  Outer a = Load("angle_deg: 33.3\nname: x y\ncells: [[0, 7]]\ninner:\n  length_mm: 17\n");
  const std::string text = Save([&a](FieldVisitor& v) { a.Fields(v); });
  const Outer b = Load(text);
  EXPECT_NEAR(b.angle, a.angle, 1e-15);
  EXPECT_EQ(b.inner.length, a.inner.length);
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.cells, a.cells);
  Outer c = b;
  EXPECT_EQ(Save([&c](FieldVisitor& v) { c.Fields(v); }), text);  // saving is stable
  EXPECT_NE(text.find("# a length [1, 100] mm"), std::string::npos) << text;
}

TEST(YamlFields, AutoFieldsTakeAutoOrANumberInRange) {
  const Outer a = Load("inner:\n  gap_mm: 2.5\n  points: auto\n");
  ASSERT_TRUE(a.inner.gap.has_value());
  EXPECT_DOUBLE_EQ(*a.inner.gap, 0.0025);
  EXPECT_FALSE(a.inner.points.has_value());
  const Outer b = Load("inner:\n  gap_mm: auto\n");
  EXPECT_FALSE(b.inner.gap.has_value());
  EXPECT_EQ(b.inner.points, 7);  // absent: the default
  EXPECT_TRUE(std::regex_search(
      ErrorOf("inner:\n  gap_mm: 50\n"),
      std::regex(R"(^test\.yaml:2: inner\.gap_mm: 50 is out of range; allowed \[0\.1, 10\] mm$)")));
  EXPECT_TRUE(
      std::regex_search(ErrorOf("inner:\n  gap_mm: wide\n"),
                        std::regex(R"(inner\.gap_mm: expected a number or auto, got 'wide')")));
  EXPECT_TRUE(std::regex_search(ErrorOf("inner:\n  points: 2.5\n"),
                                std::regex(R"(inner\.points: expected a whole number or auto)")));
  // saved as written, and loaded back the same
  Outer c = a;
  const std::string text = Save([&c](FieldVisitor& v) { c.Fields(v); });
  EXPECT_NE(text.find("gap_mm: 2.5"), std::string::npos) << text;
  EXPECT_NE(text.find("points: auto"), std::string::npos) << text;
  const Outer d = Load(text);
  EXPECT_EQ(d.inner.gap, a.inner.gap);
  EXPECT_EQ(d.inner.points, a.inner.points);
  Outer e;
  const std::string table = Describe([&e](FieldVisitor& v) { e.Fields(v); });
  EXPECT_NE(table.find("| `inner.gap_mm` | auto | mm | 0.1 to 10, auto |"), std::string::npos)
      << table;
}

TEST(YamlFields, SourceMapGivesLinesOfKeys) {
  Outer o;
  const SourceMap source =
      LoadText("on: true\n\ninner:\n  count: 1\ncells:\n  - [0, 1]\n  - [2, 3]\n", "t.yaml",
               [&o](FieldVisitor& v) { o.Fields(v); });
  EXPECT_EQ(source.LineOf("inner.count"), 4);
  EXPECT_EQ(source.LineOf("inner"), 3);
  EXPECT_EQ(source.LineOf("angle_deg"), 0);
  // each item of a cell list, for messages about holes that conflict
  EXPECT_EQ(source.LineOf("cells[0]"), 6);
  EXPECT_EQ(source.LineOf("cells[1]"), 7);
}

TEST(YamlFields, DuplicateKeyNamesBothLinesAndTheDottedKey) {
  using ::testing::HasSubstr;
  EXPECT_THAT(ErrorOf("on: true\nname: a\non: false\n"),
              HasSubstr("test.yaml:3: on: duplicate key; first given on line 1"));
  EXPECT_THAT(ErrorOf("inner:\n  count: 1\n  length_mm: 5\n  count: 7\n"),
              HasSubstr("test.yaml:4: inner.count: duplicate key; first given on line 2"));
  // a second section is refused before its bad values could be missed
  EXPECT_THAT(ErrorOf("inner:\n  count: 1\nangle_deg: 3\ninner:\n  bogus: 99\n"),
              HasSubstr("test.yaml:4: inner: duplicate key; first given on line 1"));
  // inside lists too, with the item's index in the key
  const auto doc = [](const std::string& text) {
    return test_files::ErrorOf([&] { ParseDocument(text, "sweep.yaml"); });
  };
  EXPECT_THAT(doc("cells:\n  - {a: 1}\n  - a: 1\n    b: 2\n    a: 3\n"),
              HasSubstr("sweep.yaml:5: cells[1].a: duplicate key; first given on line 3"));
  EXPECT_THAT(doc("? [1, 2]\n: 3\n"), HasSubstr("sweep.yaml:1: a key must be plain text"));
  EXPECT_EQ(doc("a: {b: 1, c: [1, {b: 2}]}\nb: 1\n"), "no error");  // the same key in other maps
}

TEST(YamlFields, SecondDocumentIsRefusedAtItsLine) {
  using ::testing::HasSubstr;
  EXPECT_THAT(ErrorOf("on: true\n---\non: false\n"),
              HasSubstr("test.yaml:2: a second YAML document"));
  EXPECT_THAT(ErrorOf("---\non: true\n...\nname: b\n"),
              HasSubstr("test.yaml:4: a second YAML document"));
  EXPECT_EQ(Load("---\non: false\n...\n").on, false);  // one document, marked, is fine
}

TEST(YamlFields, OnlyRegularFilesAreRead) {
  using ::testing::HasSubstr;
  Outer o;
  const auto load = [&o](const std::string& path) {
    return [&o, path] { LoadFile(path, [&o](FieldVisitor& v) { o.Fields(v); }); };
  };
  const std::string dir =
      (std::filesystem::temp_directory_path() / "traytwin_yaml_dir.yaml").string();
  std::filesystem::create_directories(dir);
  EXPECT_THROW(load(dir)(), InputError);
  try {
    load(dir)();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("traytwin_yaml_dir.yaml: not a regular file (a directory)"));
  }
  const std::string fifo = test_files::MakeFifo("scene.yaml");
  ASSERT_FALSE(fifo.empty());
  EXPECT_THAT(test_files::ErrorWithoutBlocking(fifo, load(fifo)),
              HasSubstr("not a regular file (a FIFO)"));
  EXPECT_THAT(test_files::ErrorWithoutBlocking("/dev/null", load("/dev/null")),
              HasSubstr("not a regular file (a device)"));
}

TEST(YamlFields, MessagesQuoteOnlyAnExcerptOfABadValue) {
  const std::string value(5000, 'x');
  const std::string message = ErrorOf("angle_deg: " + value + "\n");
  EXPECT_THAT(message, ::testing::HasSubstr("got '" + std::string(40, 'x') + "...'"));
  EXPECT_LT(message.size(), 120u) << message;
  const std::string key = ErrorOf(value + ": 1\n");
  EXPECT_LT(key.size(), 200u) << key;
  try {
    Override("on: true\n", "t.yaml", "name", "[" + value);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                ::testing::HasSubstr("'[" + std::string(39, 'x') + "...' is not a YAML value"));
    EXPECT_LT(std::string(e.what()).size(), 200u);
  }
  EXPECT_EQ(Excerpt("a\nb"), "a\\nb");
  EXPECT_EQ(Excerpt(std::string(50, 'y'), 10), "yyyyyyyyyy...");
  // never cut inside a character: 'é' is two bytes
  EXPECT_EQ(Excerpt("abcd\xc3\xa9"
                    "fg",
                    5),
            "abcd...");
}

TEST(YamlFields, OverrideRefusesDuplicateKeysInTheFileOrTheValue) {
  using ::testing::HasSubstr;
  try {
    Override("on: true\non: false\n", "t.yaml", "name", "x");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.yaml:2: on: duplicate key; first given on line 1"));
  }
  EXPECT_THROW(Override("on: true\n", "t.yaml", "inner", "{count: 1, count: 2}"), InputError);
}

TEST(YamlFields, FormatNumberIsShortestExact) {
  EXPECT_EQ(FormatNumber(24), "24");
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(std::stod(FormatNumber(1.0 / 3)), 1.0 / 3);
}

}  // namespace
}  // namespace traytwin::yaml
