// The fuzz harnesses' smoke run: every reader of a file from outside, on valid seeds (which
// it must accept: the harness reaches the reader's end) and on a fixed number of their
// mutations (bit flips, byte changes, cut, repeated and inserted ranges, numbers made
// huge, negative or NaN, lines dropped or swapped), none of which may crash or escape as
// anything but a refusal. The regression inputs in fuzz/regressions/<target>/ (inputs that
// once crashed) run first. Long runs: fuzz/run.sh (libFuzzer).
//
// SHIMMY_FUZZ_SEEDS=DIR writes the seeds to DIR/<target>/ (fuzz/run.sh's corpus).
#include "fuzz/harnesses.h"
#include "mesh/gmsh_session.h"
#include "mesh/inp_writer.h"
#include "tests/support/box_mesh.h"
#include "tests/support/stage_runner.h"

#include <fmt/format.h>
#include <gmsh.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <random>

namespace shimmy::fuzz {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

Bytes bytes_of(const std::string& s) { return Bytes(s.begin(), s.end()); }

/// `text` with every `file = "...stl"` line naming the scratch folder's part.stl.
std::string with_scratch_geometry(std::string text) {
  const auto at = text.find("file = \"");
  if (at == std::string::npos) return text;
  const auto end = text.find('\n', at);
  return text.replace(at, end - at, "file = \"part.stl\"");
}

/// Valid inputs of every target, made once (meshing and reducing a small bar).
const std::map<Target, std::vector<Bytes>>& seeds() {
  static const std::map<Target, std::vector<Bytes>> all = [] {
    std::map<Target, std::vector<Bytes>> s;
    const std::filesystem::path src = SHIMMY_SOURCE_DIR;
    const auto dir = test::fresh_directory(fmt::format("fuzz-seeds-{}", ::getpid()));  // one per test process
    // Part files.
    s[Target::part_file].push_back(bytes_of(test::good_part("part.stl")));
    for (const char* p : {"cylinder", "piston", "upper_link"}) {
      std::ifstream in(src / "data/nose_gear/parts" / (std::string(p) + ".toml"));
      s[Target::part_file].push_back(bytes_of(with_scratch_geometry({std::istreambuf_iterator<char>(in), {}})));
    }
    // A bar through the mesh and reduce stages, and its mode set where model files look.
    test::write(dir / "box.stl", test::k_box_stl);
    std::string part = test::good_part();
    part.replace(part.find("size = 8.0"), 10, "size = 20.0");  // a coarse bar: seeds of tens of kB
    test::write(dir / "bar.toml", part.substr(0, part.find("[interfaces.tip]")));
    EXPECT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "bar.toml -o bar.fe.h5 -q").code, 0);
    EXPECT_EQ(test::run_stage(SHIMMY_REDUCE_EXE, dir, "bar.fe.h5 -o bar.modes.h5 --modes 2 --no-view -q").code, 0);
    s[Target::fe_h5].push_back(slurp(dir / "bar.fe.h5"));
    s[Target::modes_h5].push_back(slurp(dir / "bar.modes.h5"));
    std::filesystem::copy_file(dir / "bar.modes.h5", scratch_directory() / "bar.modes.h5",
                               std::filesystem::copy_options::overwrite_existing);
    // Model files, and the model.h5 of two of them.
    for (const char* m : {"data/caster/model.toml", "tests/data/simple_gear/model.toml"}) {
      std::ifstream in(src / m);
      s[Target::model_file].push_back(Bytes(std::istreambuf_iterator<char>(in), {}));
    }
    s[Target::model_file].push_back(bytes_of(test::k_clamped_bar_model));
    test::write(dir / "flexible.toml", test::k_clamped_bar_model);
    EXPECT_EQ(test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "flexible.toml -o flexible.h5 -q").code, 0);
    EXPECT_EQ(
        test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, (src / "data/caster/model.toml").string() + " -o caster.h5 -q").code,
        0);
    s[Target::model_h5].push_back(slurp(dir / "flexible.h5"));
    s[Target::model_h5].push_back(slurp(dir / "caster.h5"));
    // Abaqus decks of quadratic tetrahedra and hexahedra, with a node set.
    for (const auto type : {mesh::ElementType::tet10, mesh::ElementType::hex20}) {
      const auto p = dir / "deck.inp";
      mesh::write_inp(test::box_mesh(type, Vector3(0.1, 0.02, 0.02), {2, 1, 1}), p, "*NSET, NSET=ROOT\n1, 2, 3\n");
      s[Target::inp].push_back(slurp(p));
    }
    // Gmsh meshes in formats 2.2 and 4.1.
    {
      mesh::GmshSession session;
      gmsh::model::add("box");
      gmsh::model::occ::addBox(0, 0, 0, 0.1, 0.02, 0.02);
      gmsh::model::occ::synchronize();
      gmsh::model::setPhysicalName(3, gmsh::model::addPhysicalGroup(3, {1}), "solid");
      gmsh::option::setNumber("Mesh.MeshSizeMax", 0.03);
      gmsh::option::setNumber("Mesh.ElementOrder", 2);
      gmsh::model::mesh::generate(3);
      for (const double version : {2.2, 4.1}) {
        gmsh::option::setNumber("Mesh.MshFileVersion", version);
        gmsh::write((dir / "box.msh").string());
        s[Target::msh].push_back(slurp(dir / "box.msh"));
      }
    }
    if (const char* out = std::getenv("SHIMMY_FUZZ_SEEDS")) {
      for (const auto& t : targets()) {
        const auto d = std::filesystem::path(out) / std::string(t.name);
        std::filesystem::create_directories(d);
        for (std::size_t k = 0; k < s[t.target].size(); ++k) {
          std::ofstream(d / fmt::format("seed_{}{}", k, t.extension), std::ios::binary)
              .write(reinterpret_cast<const char*>(s[t.target][k].data()),
                     static_cast<std::streamsize>(s[t.target][k].size()));
        }
      }
    }
    return s;
  }();
  return all;
}

/// One to three random edits of the kinds fuzzers make, deterministic in `rng`.
Bytes mutate(Bytes b, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return n == 0 ? std::size_t{0} : static_cast<std::size_t>(rng() % n); };
  static const char* k_numbers[] = {"-1", "0", "nan", "inf", "1e308", "-1e308", "99999999999", "2147483648", "1e-320"};
  const int n_edits = 1 + static_cast<int>(rng() % 3);
  for (int e = 0; e < n_edits && !b.empty(); ++e) {
    const std::size_t at = pick(b.size());
    switch (rng() % 9) {
      case 0:
        b[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        b[at] = static_cast<std::uint8_t>(rng());
        break;
      case 2:
        b.erase(b.begin() + static_cast<long>(at),
                b.begin() + static_cast<long>(std::min(b.size(), at + 1 + pick(16))));
        break;
      case 3:
        for (std::size_t k = pick(8) + 1; k > 0; --k)
          b.insert(b.begin() + static_cast<long>(at), static_cast<std::uint8_t>(rng()));
        break;
      case 4: {
        const std::size_t len = std::min(b.size() - at, 1 + pick(64));
        const Bytes piece(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at + len));
        b.insert(b.begin() + static_cast<long>(pick(b.size())), piece.begin(), piece.end());
        break;
      }
      case 5:
        b.resize(at);
        break;
      case 6: {  // a number made hostile: the digits at `at` replaced
        std::size_t i = at;
        while (i < b.size() && !(b[i] >= '0' && b[i] <= '9')) ++i;
        std::size_t j = i;
        while (j < b.size() && ((b[j] >= '0' && b[j] <= '9') || b[j] == '.' || b[j] == 'e' || b[j] == '-')) ++j;
        const std::string n = k_numbers[pick(std::size(k_numbers))];
        b.erase(b.begin() + static_cast<long>(i), b.begin() + static_cast<long>(j));
        b.insert(b.begin() + static_cast<long>(std::min(i, b.size())), n.begin(), n.end());
        break;
      }
      case 7: {  // a line dropped
        auto begin = std::find(b.rbegin() + static_cast<long>(b.size() - at), b.rend(), '\n').base();
        auto end = std::find(b.begin() + static_cast<long>(at), b.end(), '\n');
        if (end != b.end()) ++end;
        b.erase(begin, end);
        break;
      }
      default: {  // a line repeated
        auto begin = std::find(b.rbegin() + static_cast<long>(b.size() - at), b.rend(), '\n').base();
        auto end = std::find(b.begin() + static_cast<long>(at), b.end(), '\n');
        Bytes line(begin, end);
        line.push_back('\n');
        const auto where = end - b.begin();  // iterators die with the insertion
        b.insert(b.begin() + where, line.begin(), line.end());
        break;
      }
    }
  }
  return b;
}

class FuzzSmoke : public ::testing::TestWithParam<TargetInfo> {};

TEST_P(FuzzSmoke, SeedsAreReadAndMutationsNeverCrashOrEscape) {
  const TargetInfo& t = GetParam();
  const auto& inputs = seeds().at(t.target);
  ASSERT_FALSE(inputs.empty());
  // The last input goes to disk before it is read: a crash leaves its reproducer.
  const auto dir = test::fresh_directory(fmt::format("fuzz-smoke-{}", t.name));
  const auto last = dir / fmt::format("last_input{}", t.extension);
  auto run = [&](const Bytes& b) {
    std::ofstream(last, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    try {
      return run_one(t.target, b);
    } catch (const std::exception& e) {
      ADD_FAILURE() << t.name << ": " << typeid(e).name() << " escaped: " << e.what() << " (input kept as " << last
                    << ")";
    }
    return false;
  };
  const auto regressions = std::filesystem::path(SHIMMY_SOURCE_DIR) / "fuzz/regressions" / std::string(t.name);
  if (std::filesystem::is_directory(regressions)) {
    for (const auto& f : std::filesystem::directory_iterator(regressions)) (void)run(slurp(f.path()));
  }
  int accepted_seeds = 0;
  for (const auto& s : inputs) accepted_seeds += run(s) ? 1 : 0;
  // Model files naming absent mode sets are refused; every other seed is a good file.
  EXPECT_GE(accepted_seeds, t.target == Target::model_file ? 2 : static_cast<int>(inputs.size())) << t.name;
  std::mt19937_64 rng(20261216);
  const bool binary = t.extension.find("h5") != std::string_view::npos;
  const int per_seed = binary ? 300 : 1000;
  int refused = 0, accepted = 0;
  for (const auto& s : inputs) {
    for (int k = 0; k < per_seed; ++k) (run(mutate(s, rng)) ? accepted : refused)++;
  }
  RecordProperty("refused", refused);
  RecordProperty("accepted", accepted);
  std::printf("fuzz smoke %s: %d mutations, %d refused, %d read\n", std::string(t.name).c_str(), refused + accepted,
              refused, accepted);
}

INSTANTIATE_TEST_SUITE_P(Readers, FuzzSmoke, ::testing::ValuesIn(targets()),
                         [](const ::testing::TestParamInfo<TargetInfo>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace shimmy::fuzz
