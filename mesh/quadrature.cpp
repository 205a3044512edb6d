#include "mesh/quadrature.h"

#include "io/check.h"

#include <cmath>
#include <stdexcept>

namespace shimmy::mesh {
namespace {

void add_tet_orbit_4(QuadratureRule& rule, double a, double w) {
  const double b = 1.0 - 3.0 * a;
  // Barycentric (a, a, a, b) and permutations; reference coordinates are L2, L3, L4.
  rule.points.emplace_back(a, a, a);
  rule.points.emplace_back(b, a, a);
  rule.points.emplace_back(a, b, a);
  rule.points.emplace_back(a, a, b);
  for (int i = 0; i < 4; ++i) rule.weights.push_back(w);
}

void add_tet_orbit_6(QuadratureRule& rule, double a, double w) {
  const double b = 0.5 - a;
  // Barycentric (a, a, b, b) and its 6 distinct permutations.
  const double l[6][4] = {{a, a, b, b}, {a, b, a, b}, {a, b, b, a}, {b, a, a, b}, {b, a, b, a}, {b, b, a, a}};
  for (const auto& p : l) {
    rule.points.emplace_back(p[1], p[2], p[3]);
    rule.weights.push_back(w);
  }
}

QuadratureRule make_tet_rule(int degree) {
  QuadratureRule rule;
  if (degree <= 1) {
    rule.points.emplace_back(0.25, 0.25, 0.25);
    rule.weights.push_back(1.0 / 6.0);
    rule.degree = 1;
  } else if (degree == 2) {
    const double a = (5.0 - std::sqrt(5.0)) / 20.0;
    add_tet_orbit_4(rule, a, 1.0 / 24.0);
    rule.degree = 2;
  } else if (degree <= 5) {
    // Walkington (2000), 14 points, degree 5, weights scaled to the volume 1/6.
    add_tet_orbit_4(rule, 0.0927352503108912264, 0.01224884051939365826);
    add_tet_orbit_4(rule, 0.3108859192633006097, 0.01878132095300264180);
    add_tet_orbit_6(rule, 0.0455037041256496494, 0.007091003462846911);
    rule.degree = 5;
  } else {
    SHIMMY_FAIL("tet_rule: degree {} above 5 not available", degree);
  }
  return rule;
}

QuadratureRule make_hex_rule(int n) {
  std::vector<double> x;
  std::vector<double> w;
  if (n == 1) {
    x = {0.0};
    w = {2.0};
  } else if (n == 2) {
    const double g = 1.0 / std::sqrt(3.0);
    x = {-g, g};
    w = {1.0, 1.0};
  } else if (n == 3) {
    const double g = std::sqrt(0.6);
    x = {-g, 0.0, g};
    w = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  } else {
    SHIMMY_FAIL("hex_gauss_rule: n = {} must be 1, 2 or 3", n);
  }
  QuadratureRule rule;
  for (std::size_t k = 0; k < x.size(); ++k) {
    for (std::size_t j = 0; j < x.size(); ++j) {
      for (std::size_t i = 0; i < x.size(); ++i) {
        rule.points.emplace_back(x[i], x[j], x[k]);
        rule.weights.push_back(w[i] * w[j] * w[k]);
      }
    }
  }
  rule.degree = 2 * n - 1;
  return rule;
}

}  // namespace

const QuadratureRule& tet_rule(int degree) {
  static const QuadratureRule r1 = make_tet_rule(1);
  static const QuadratureRule r2 = make_tet_rule(2);
  static const QuadratureRule r5 = make_tet_rule(5);
  if (degree <= 1) return r1;
  if (degree == 2) return r2;
  if (degree <= 5) return r5;
  SHIMMY_FAIL("tet_rule: degree {} above 5 not available", degree);
}

const QuadratureRule& hex_gauss_rule(int n) {
  static const QuadratureRule r1 = make_hex_rule(1);
  static const QuadratureRule r2 = make_hex_rule(2);
  static const QuadratureRule r3 = make_hex_rule(3);
  switch (n) {
    case 1:
      return r1;
    case 2:
      return r2;
    case 3:
      return r3;
    default:
      SHIMMY_FAIL("hex_gauss_rule: n = {} must be 1, 2 or 3", n);
  }
}

}  // namespace shimmy::mesh
