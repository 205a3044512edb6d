#pragma once
/// \file Branch output: an HDF5 branch file (schema shimmy.branch v1, see docs/schema.md)
/// holding every branch's states, parameters, eigenvalues, stability and labelled special
/// points, and a CSV summary of the special points.

#include "analyse/bifurcation.h"
#include "io/atomic_output.h"
#include "io/provenance.h"

#include <filesystem>

namespace shimmy::analyse {

struct NamedBranch {
  std::string name;
  const Branch* branch;
};

/// What the pictures and scripts call the states and parameters (either may be empty).
struct BranchLabels {
  std::vector<std::string> state_names;
  std::vector<std::string> parameter_units;  // per parameter, "" when dimensionless or unknown
};

/// Writes all branches atomically (nothing appears if writing fails).
void write_branch_file(const std::filesystem::path& path, const std::vector<NamedBranch>& branches,
                       io::Provenance provenance, const BranchLabels& labels = {});
/// One row per special point: branch, label, type, every parameter, omega, frequency_hz,
/// l1, criticality, located, note.
void write_special_points_csv(const std::filesystem::path& path, const std::vector<NamedBranch>& branches);
/// Both, into a set the caller commits with its other outputs (they appear together).
void write_branch_file(io::OutputSet& outputs, const std::filesystem::path& path,
                       const std::vector<NamedBranch>& branches, io::Provenance provenance,
                       const BranchLabels& labels = {});
void write_special_points_csv(io::OutputSet& outputs, const std::filesystem::path& path,
                              const std::vector<NamedBranch>& branches);

/// Reads back one branch (u, p, eigenvalues, unstable, special points' type/u/p/omega/l1).
[[nodiscard]] Branch read_branch(const std::filesystem::path& path, const std::string& name);

}  // namespace shimmy::analyse
