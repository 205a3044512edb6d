#pragma once
/// \file Linear isotropic elastic material.

#include <string>

namespace shimmy::mesh {

struct Material {
  std::string name = "steel";
  double youngs_modulus = 2.0e11;  ///< E [Pa]
  double poisson_ratio = 0.3;      ///< nu [-], -1 < nu < 0.5
  double density = 7860.0;         ///< rho [kg/m^3]

  /// Lame parameters.
  [[nodiscard]] double lambda() const {
    return youngs_modulus * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
  }
  [[nodiscard]] double mu() const { return youngs_modulus / (2.0 * (1.0 + poisson_ratio)); }
};

}  // namespace shimmy::mesh
