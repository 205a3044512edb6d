#pragma once
/// \file Linear isotropic elastic material.

#include <string>

namespace shimmy::mesh {

/// The largest Young's modulus and density a part file may give: ten times the stiffest
/// material's (diamond, about 1.2e12 Pa) and a few times the densest's (osmium, 22600 kg/m^3).
inline constexpr double k_max_youngs_modulus = 1e13;
inline constexpr double k_max_density = 1e5;

struct Material {
  std::string name = "steel";
  double youngs_modulus = 2.0e11;  ///< E [Pa], at most k_max_youngs_modulus
  double poisson_ratio = 0.3;      ///< nu [-], -1 < nu < 0.5
  double density = 7860.0;         ///< rho [kg/m^3]

  /// Lame parameters.
  [[nodiscard]] double lambda() const {
    return youngs_modulus * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
  }
  [[nodiscard]] double mu() const { return youngs_modulus / (2.0 * (1.0 + poisson_ratio)); }
};

}  // namespace shimmy::mesh
