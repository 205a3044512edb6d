// Strict TOML reading: unknown keys, types, NaN and ranges are reported with file and line.
#include "io/error.h"
#include "io/toml_reader.h"
#include "tests/support/calculix.h"

#include <gtest/gtest.h>

#include <fstream>

namespace shimmy::io {
namespace {

std::string error_of(const std::string& text, const std::function<void(TomlTable&)>& read) {
  const auto dir = test::fresh_directory("toml");
  { std::ofstream(dir / "in.toml") << text; }
  try {
    const toml::table t = parse_toml_file(dir / "in.toml");
    TomlTable root(t, "in.toml", "");
    read(root);
    root.finish();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TomlReader, UnknownKeyIsReportedWithLineAndExpectedKeys) {
  const std::string msg = error_of("a = 1.0\n\nbee = 2\n", [](TomlTable& t) { (void)t.number("a"); });
  EXPECT_NE(msg.find("in.toml:3: unknown key 'bee'; expected one of: a"), std::string::npos) << msg;
}

TEST(TomlReader, NanAndOutOfRangeNumbersAreRejected) {
  EXPECT_NE(error_of("nu = nan\n", [](TomlTable& t) { (void)t.number("nu"); }).find("in.toml:1: key 'nu': expected a finite number"),
            std::string::npos);
  const std::string range = error_of("[material]\nnu = 0.7\n", [](TomlTable& t) {
    auto m = t.table("material");
    (void)m.number("nu", -1.0, 0.5);
    m.finish();
  });
  EXPECT_NE(range.find("in.toml:2: key 'material.nu': value 0.7 is out of range, expected -1 .. 0.5"), std::string::npos)
      << range;
  EXPECT_NE(error_of("x = \"text\"\n", [](TomlTable& t) { (void)t.number("x"); }).find("expected a number, found a string"),
            std::string::npos);
  EXPECT_NE(error_of("y = 1\n", [](TomlTable& t) { (void)t.number("x"); }).find("missing key 'x'"), std::string::npos);
  EXPECT_NE(error_of("y = [1, \n", [](TomlTable&) {}).find("TOML syntax error"), std::string::npos);
}

TEST(TomlReader, ValidInputPasses) {
  EXPECT_EQ(error_of("a = 1\nb = [1, 2, 3]\n[t]\nc = \"x\"\n", [](TomlTable& t) {
              EXPECT_EQ(t.number("a"), 1.0);
              EXPECT_EQ(t.vector3("b")[2], 3.0);
              auto sub = t.table("t");
              EXPECT_EQ(sub.choice("c", {"x", "y"}), "x");
              sub.finish();
            }),
            "");
}

}  // namespace
}  // namespace shimmy::io
