// The complete example of docs/continuation.md: a van der Pol oscillator with a forcing
// parameter, continued in mu; its Hopf point at mu = 0 is found, refined, classified and
// continued in (mu, k). Built as `example_continuation` and run by ctest.
#include "analyse/bifurcation.h"
#include "analyse/branch_file.h"

#include <cmath>
#include <cstdio>

namespace an = shimmy::analyse;

// 1. The model: x'' - (mu - x^2) x' + k x = 0 as a first-order system. One templated
//    residual; the engine differentiates it exactly (forward-mode AD).
struct VanDerPol {
  int dimension() const { return 2; }
  std::vector<std::string> parameter_names() const { return {"mu", "k"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    f[0] = u[1];
    f[1] = (p[0] - u[0] * u[0]) * u[1] - p[1] * u[0];
  }
};

int main() {
  // 2. Wrap it: F, F_u, F_p, B, second and third derivatives all come from rhs<T>.
  an::AutoDiffSystem<VanDerPol> system(VanDerPol{});
  an::Vector u(2), p(2);
  u << 0.0, 0.0;
  p << -1.0, 4.0;

  // 3. Continue equilibria in mu from -1 to 1 with stability and detection.
  an::BranchOptions options;
  options.continuation.parameter_max = 1.0;
  options.continuation.max_step = 0.2;
  const an::Branch branch = an::continue_equilibria(system, u, p, /*parameter=*/0, options);
  for (const an::SpecialPoint& s : branch.special)
    std::printf("%s at mu = %.12f, omega = %.12f, l1 = %.6f (%s)\n", an::label(s.type), s.p[0], s.omega, s.l1,
                s.l1 < 0 ? "supercritical" : "subcritical");

  // 4. Continue the Hopf point in (mu, k): the curve is mu = 0 with omega = sqrt(k).
  an::CurveOptions curve_options;
  curve_options.second_min = 1.0;
  curve_options.second_max = 9.0;
  curve_options.continuation.max_step = 0.5;
  const an::Branch curve = an::continue_hopf_curve(system, branch.special.at(0), 0, 1, curve_options);
  std::printf("Hopf curve: %zu points, last k = %.3f, omega = %.6f\n", curve.u.size(), curve.p.back()[1],
              curve.omega.back());

  // 5. Save both branches (HDF5, schema shimmy.branch) and the special points (CSV).
  shimmy::io::Provenance provenance;
  provenance.program = "continuation_example";
  an::write_branch_file("vanderpol.h5", {{"equilibria", &branch}, {"hopf", &curve}}, provenance);
  an::write_special_points_csv("vanderpol.csv", {{"equilibria", &branch}, {"hopf", &curve}});

  // The checks the ctest run relies on.
  const an::SpecialPoint& h = branch.special.at(0);
  const bool ok = h.type == an::PointType::hopf && std::abs(h.p[0]) < 1e-10 && std::abs(h.omega - 2.0) < 1e-10 &&
                  h.l1 < 0 && std::abs(curve.omega.back() - std::sqrt(curve.p.back()[1])) < 1e-8;
  return ok ? 0 : 1;
}
