// Quadrature rules integrate monomials exactly up to their stated degree.
#include "mesh/quadrature.h"

#include <gtest/gtest.h>

#include <cmath>

namespace shimmy::mesh {
namespace {

double factorial(int n) { return n <= 1 ? 1.0 : n * factorial(n - 1); }

// Exact integral of x^a y^b z^c over the unit tetrahedron: a! b! c! / (a + b + c + 3)!.
double tet_monomial(int a, int b, int c) {
  return factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3);
}

// Exact integral of x^a y^b z^c over [-1, 1]^3.
double hex_monomial(int a, int b, int c) {
  auto one = [](int p) { return p % 2 == 1 ? 0.0 : 2.0 / (p + 1); };
  return one(a) * one(b) * one(c);
}

double integrate(const QuadratureRule& rule, int a, int b, int c) {
  double sum = 0.0;
  for (std::size_t q = 0; q < rule.size(); ++q) {
    const auto& p = rule.points[q];
    sum += rule.weights[q] * std::pow(p[0], a) * std::pow(p[1], b) * std::pow(p[2], c);
  }
  return sum;
}

TEST(Quadrature, TetrahedronRulesAreExactToTheirDegree) {
  for (int degree : {1, 2, 5}) {
    const QuadratureRule& rule = tet_rule(degree);
    EXPECT_EQ(rule.degree, degree);
    for (int a = 0; a <= degree; ++a) {
      for (int b = 0; a + b <= degree; ++b) {
        for (int c = 0; a + b + c <= degree; ++c) {
          EXPECT_NEAR(integrate(rule, a, b, c), tet_monomial(a, b, c), 1e-15)
              << "degree " << degree << " monomial " << a << b << c;
        }
      }
    }
    for (double w : rule.weights) EXPECT_GT(w, 0.0);
  }
}

TEST(Quadrature, FourteenPointRuleIsNotExactAtDegreeSix) {
  // Guards the test above: the check is able to fail.
  EXPECT_GT(std::abs(integrate(tet_rule(5), 6, 0, 0) - tet_monomial(6, 0, 0)), 1e-8);
}

TEST(Quadrature, HexahedronGaussRulesAreExactPerDirection) {
  for (int n : {1, 2, 3}) {
    const QuadratureRule& rule = hex_gauss_rule(n);
    EXPECT_EQ(rule.size(), static_cast<std::size_t>(n * n * n));
    for (int a = 0; a <= 2 * n - 1; ++a) {
      for (int b = 0; b <= 2 * n - 1; ++b) {
        EXPECT_NEAR(integrate(rule, a, b, 2 * n - 1 - (a + b) % 2), hex_monomial(a, b, 2 * n - 1 - (a + b) % 2), 1e-14);
      }
    }
  }
}

}  // namespace
}  // namespace shimmy::mesh
