// External references: CalculiX's own test examples (Debian calculix-ccx-test) and a live
// run of Debian's calculix-ccx on a Tet10 mesh made here.
#include "mesh/assembly.h"
#include "mesh/inp_reader.h"
#include "mesh/inp_writer.h"
#include "tests/support/box_mesh.h"
#include "tests/support/calculix.h"
#include "tests/support/modal.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>

namespace shimmy::mesh {
namespace {

std::vector<double> deck_frequencies(const InpDeck& deck, int n, const AssemblyOptions& options) {
  const Material material{"deck", *deck.youngs_modulus, *deck.poisson_ratio, *deck.density};
  const FeMatrices fe = assemble(deck.mesh, material, options);
  std::vector<bool> keep(static_cast<std::size_t>(deck.mesh.n_dofs()), true);
  for (const auto& b : deck.boundaries) {
    for (Index node : b.nodes) {
      for (int d = b.first_dof; d <= b.last_dof && d <= 3; ++d)
        keep[static_cast<std::size_t>(3 * node + d - 1)] = false;
    }
  }
  const test::Modes modes = test::lowest_modes(fe.stiffness, fe.mass, keep, n, 0.0);
  std::vector<double> f;
  for (Index k = 0; k < modes.eigenvalues.size(); ++k) f.push_back(modes.frequency_hz(k));
  return f;
}

InpDeck example_deck(const std::string& name) {
  const auto dir = test::fresh_directory("ccx-" + name);
  const auto inp = dir / (name + ".inp");
  const std::string gz = std::string(SHIMMY_CCX_EXAMPLES) + "/" + name + ".inp.gz";
  EXPECT_EQ(test::run(fmt::format("gzip -dc '{}' > '{}'", gz, inp.string())), 0);
  return read_inp(inp);
}

void expect_reference(const std::string& name, ElementType type, double rtol,
                      const AssemblyOptions& options = {.progress = false}) {
  const InpDeck deck = example_deck(name);
  ASSERT_EQ(deck.mesh.blocks.size(), 1u);
  EXPECT_EQ(deck.mesh.blocks[0].type, type);
  ASSERT_TRUE(deck.youngs_modulus && deck.poisson_ratio && deck.density);
  const auto reference = test::read_ccx_frequencies(std::string(SHIMMY_CCX_EXAMPLES) + "/" + name + ".dat.ref");
  ASSERT_EQ(reference.size(), 10u);
  const auto ours = deck_frequencies(deck, 10, options);
  for (std::size_t k = 0; k < reference.size(); ++k) {
    EXPECT_NEAR(ours[k] / reference[k], 1.0, rtol)
        << name << " mode " << k + 1 << ": " << ours[k] << " vs " << reference[k];
  }
}

// CalculiX integrates the C3D20R mass with the reduced 2x2x2 rule: with that rule the
// reference is reproduced to round-off; shimmy's default full-rule mass (positive definite,
// which the reduce stage needs) stays within 0.3 %.
TEST(CalculixReference, Beamf_C3D20R_FrequenciesMatchDatRef) {
  expect_reference("beamf", ElementType::hex20r, 1e-6, {.hex20r_mass_points = 2, .progress = false});
  expect_reference("beamf", ElementType::hex20r, 3e-3);
}

TEST(CalculixReference, Beam8f_C3D8_FrequenciesMatchDatRef) { expect_reference("beam8f", ElementType::hex8, 1e-6); }

// Writes a clamped Tet10 block as a CalculiX deck, runs ccx, compares frequencies.
TEST(CalculixReference, Tet10BlockAgreesWithCcxRunHere) {
  const VolumeMesh m = test::box_mesh(ElementType::tet10, Vector3(0.2, 0.04, 0.03), {10, 2, 2}, 0.15, 5);
  const auto dir = test::fresh_directory("ccx-tet10");
  {
    VolumeMesh deck = m;
    deck.node_sets = {{"FIX", test::nodes_on_plane(m, 0, 0.0)}};
    write_inp(deck, dir / "block.inp",
              "*BOUNDARY\nFIX, 1, 3\n*MATERIAL, NAME=STEEL\n*ELASTIC\n2.0e11, 0.3\n*DENSITY\n7860.\n"
              "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n*STEP\n*FREQUENCY\n8\n*END STEP\n");
  }
  ASSERT_EQ(
      test::run(fmt::format("cd '{}' && OMP_NUM_THREADS=1 '{}' -i block > ccx.log 2>&1", dir.string(), SHIMMY_CCX)), 0)
      << "ccx failed, see " << (dir / "ccx.log");
  const auto reference = test::read_ccx_frequencies(dir / "block.dat");
  ASSERT_EQ(reference.size(), 8u);

  const InpDeck deck = read_inp(dir / "block.inp");
  // With CalculiX's own 4-point Tet10 mass rule the two codes agree to round-off...
  const auto same_rule = deck_frequencies(deck, 8, {.tet10_mass_degree = 2, .progress = false});
  // ...and shimmy's exact 14-point mass differs by the rule's error only.
  const auto exact_mass = deck_frequencies(deck, 8, {.progress = false});
  for (std::size_t k = 0; k < reference.size(); ++k) {
    EXPECT_NEAR(same_rule[k] / reference[k], 1.0, 1e-6) << "mode " << k + 1;
    EXPECT_NEAR(exact_mass[k] / reference[k], 1.0, 1e-3) << "mode " << k + 1;
  }
}

}  // namespace
}  // namespace shimmy::mesh
