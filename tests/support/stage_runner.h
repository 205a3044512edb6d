#pragma once
// Test support: running stage executables in a scratch directory, and a small part fixture.

#include "tests/support/calculix.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace shimmy::test {

/// A stage's exit code, its diagnostics (stderr: warnings, errors) and its results
/// (stdout: what it found and wrote).
struct StageRun {
  int code;
  std::string err;
  std::string out;
};

inline StageRun run_stage(const char* exe, const std::filesystem::path& dir, const std::string& args) {
  const int code = test::run(fmt::format("cd '{}' && '{}' {} > out.txt 2> err.txt", dir.string(), exe, args));
  auto slurp = [&](const char* name) {
    std::ifstream in(dir / name);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  return {code, slurp("err.txt"), slurp("out.txt")};
}

inline void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

/// A model of one flexible body, the bar of good_part() reduced to "bar.modes.h5" with its
/// root interface only, clamped to the ground there.
inline const char* k_clamped_bar_model = R"(
name = "clamped bar"
[bodies.bar]
modes = "bar.modes.h5"
[markers.wall]
body = "ground"
position = [0.0, 0.01, 0.01]
[markers.root]
body = "bar"
interface = "root"
[joints.clamp]
type = "fixed"
i = "wall"
j = "root"
)";
;

inline const char* k_box_stl =
    "solid box\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 20 0\n   vertex 100 20 0\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 100 20 0\n   vertex 100 0 0\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 20\n   vertex 100 0 20\n   vertex 100 20 20\n  endloop\n "
    "endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 20\n   vertex 100 20 20\n   vertex 0 20 20\n  endloop\n "
    "endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 100 0 0\n   vertex 100 0 20\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 100 0 20\n   vertex 0 0 20\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 20 0\n   vertex 0 20 20\n   vertex 100 20 20\n  endloop\n "
    "endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 20 0\n   vertex 100 20 20\n   vertex 100 20 0\n  endloop\n "
    "endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 0 20\n   vertex 0 20 20\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 20 20\n   vertex 0 20 0\n  endloop\n endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 100 0 0\n   vertex 100 20 0\n   vertex 100 20 20\n  endloop\n "
    "endfacet\n"
    " facet normal 0 0 0\n  outer loop\n   vertex 100 0 0\n   vertex 100 20 20\n   vertex 100 0 20\n  endloop\n "
    "endfacet\n"
    "endsolid box\n";

inline std::string good_part(const std::string& geometry = "box.stl") {
  return fmt::format(R"(name = "bar"
[geometry]
file = "{}"
unit = "mm"

[material]
name = "steel"
E = 2.0e11
nu = 0.226
rho = 7860.0

[mesh]
size = 8.0

[interfaces.root]
master = [0.0, 10.0, 10.0]
dofs = "all"
coupling = "rbe2"
[interfaces.root.select]
kind = "box"
min = [-0.1, -1.0, -1.0]
max = [0.1, 21.0, 21.0]

[interfaces.tip]
master = [100.0, 10.0, 10.0]
dofs = ["ux", "uy", "uz"]
coupling = "rbe3"
[interfaces.tip.select]
kind = "sphere"
center = [100.0, 10.0, 10.0]
radius = 15.0
)",
                     geometry);
}

}  // namespace shimmy::test
