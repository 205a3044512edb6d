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

TEST(TomlReader, AMisspeltKeyIsNamedWithTheKeyItProbablyMeant) {
  // A required key missing beside an unknown one a letter away: the typo is the news.
  const std::string missing = error_of("[mesh]\norder = 2\nsise = 3.0\n", [](TomlTable& t) {
    auto m = t.table("mesh");
    (void)m.number("order");
    (void)m.number("size");
    m.finish();
  });
  EXPECT_NE(missing.find("in.toml:3: unknown key 'mesh.sise': did you mean 'mesh.size'? (missing key 'mesh.size'"),
            std::string::npos)
      << missing;
  // An optional key misspelt: the unknown key gets the nearest known one.
  const std::string unknown = error_of("radius = 1.0\nlenght = 2.0\n", [](TomlTable& t) {
    (void)t.number("radius");
    (void)t.number_or("length", 1.0);
  });
  EXPECT_NE(unknown.find("in.toml:2: unknown key 'lenght' (did you mean 'length'?)"), std::string::npos) << unknown;
  // An optional key the reader only asks about (has(), as the model file's readers do for
  // keys that switch a branch): known too. 'dampng' had been listed with "expected one of:
  // free_length, i, j, stiffness, type" and no guess.
  const std::string asked = error_of("stiffness = 1.0\ndampng = 2.0\n", [](TomlTable& t) {
    (void)t.number("stiffness");
    if (t.has("damping")) (void)t.number("damping");
  });
  EXPECT_NE(
      asked.find("in.toml:2: unknown key 'dampng' (did you mean 'damping'?); expected one of: damping, stiffness"),
      std::string::npos)
      << asked;
  // Far from every known key: no guess.
  EXPECT_EQ(error_of("a = 1.0\nzzzzzz = 2\n", [](TomlTable& t) { (void)t.number("a"); }).find("did you mean"),
            std::string::npos);
}

TEST(TomlReader, AnHdf5OrBinaryFileIsNamedForWhatItIs) {
  const auto dir = test::fresh_directory("toml-binary");
  {
    std::ofstream f(dir / "model.h5", std::ios::binary);
    f.write("\x89HDF\r\n\x1a\n\0\0\0\0", 12);
  }
  {
    std::ofstream f(dir / "blob.toml", std::ios::binary);
    f.write("a = 1\n\0\x01", 8);
  }
  try {
    (void)parse_toml_file(dir / "model.h5");
    ADD_FAILURE() << "accepted an HDF5 file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model.h5: an HDF5 file, where a TOML text file was expected"),
              std::string::npos)
        << e.what();
  }
  try {
    (void)parse_toml_file(dir / "blob.toml");
    ADD_FAILURE() << "accepted a binary file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("blob.toml: a binary file"), std::string::npos) << e.what();
  }
}

TEST(TomlReader, NanAndOutOfRangeNumbersAreRejected) {
  EXPECT_NE(error_of("nu = nan\n", [](TomlTable& t) { (void)t.number("nu"); })
                .find("in.toml:1: key 'nu': expected a finite number"),
            std::string::npos);
  const std::string range = error_of("[material]\nnu = 0.7\n", [](TomlTable& t) {
    auto m = t.table("material");
    (void)m.number("nu", -1.0, 0.5);
    m.finish();
  });
  EXPECT_NE(range.find("in.toml:2: key 'material.nu': value 0.7 is out of range, expected -1 .. 0.5"),
            std::string::npos)
      << range;
  EXPECT_NE(
      error_of("x = \"text\"\n", [](TomlTable& t) { (void)t.number("x"); }).find("expected a number, found a string"),
      std::string::npos);
  EXPECT_NE(error_of("y = 1\n", [](TomlTable& t) { (void)t.number("x"); }).find("missing key 'x'"), std::string::npos);
  EXPECT_NE(error_of("y = [1, \n", [](TomlTable&) {}).find("TOML syntax error"), std::string::npos);
}

TEST(TomlReader, ANulCharacterInAStringOrKeyIsRefusedWithItsLine) {
  // Written as TOML's escape: the file itself holds no NUL byte, the string it spells does.
  const std::string value = error_of("a = 1\n[body]\nname = \"cyl\\u0000inder\"\n", [](TomlTable&) {});
  EXPECT_NE(value.find("in.toml:3: key 'body.name': contains a NUL character"), std::string::npos) << value;
  const std::string listed = error_of("names = [\"a\", \"b\\u0000\"]\n", [](TomlTable&) {});
  EXPECT_NE(listed.find("key 'names[1]': contains a NUL character"), std::string::npos) << listed;
  const std::string key = error_of("[t]\n\"k\\u0000\" = 1\n", [](TomlTable&) {});
  EXPECT_NE(key.find("in.toml:2: a key in 't': contains a NUL character"), std::string::npos) << key;
  // The same from text (a model.h5's copy of its model file).
  EXPECT_THROW((void)parse_toml_text("name = \"a\\u0000\"\n", "model_toml"), InputError);
  EXPECT_NO_THROW((void)parse_toml_text("name = \"a\\tb\"\n", "model_toml"));
}

TEST(TomlReader, ValidInputPasses) {
  EXPECT_EQ(error_of("a = 1\nb = [1, 2, 3]\n[t]\nc = \"x\"\n",
                     [](TomlTable& t) {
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
