#include "analyse/system.h"

#include "io/check.h"
#include "io/error.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

namespace shimmy::analyse {

int System::parameter_index(const std::string& name) const {
  const auto& names = parameter_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw input_error("unknown parameter '{}': the system has {}", name, fmt::join(names, ", "));
  return static_cast<int>(it - names.begin());
}

void System::jacobian_free(const Vector& u, const Vector& p, const std::vector<int>& free, SparseMatrix& fu,
                           Matrix& fp) const {
  Matrix all;
  jacobian(u, p, fu, free.empty() ? nullptr : &all);
  fp.resize(dimension(), static_cast<Eigen::Index>(free.size()));
  for (std::size_t k = 0; k < free.size(); ++k) fp.col(Eigen::Index(k)) = all.col(free[k]);
}

void System::jacobian_times(const Vector& u, const Vector& p, const Vector& x, const Vector& y, Vector& f, Vector& fx,
                            Vector& fy) const {
  SparseMatrix fu;
  residual(u, p, f);
  jacobian(u, p, fu, nullptr);
  fx = fu * x;
  fy = fu * y;
}

void System::second_derivative_rows(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2,
                                    const Vector& y1, const Vector& y2, SecondDerivativeRows& out) const {
  SecondDerivatives h;
  second_derivatives(u, p, x1, x2, h);
  out.mass_varies = h.mass_varies;
  for (int s = 0; s < 2; ++s) {
    const Vector& y = s == 0 ? y1 : y2;
    for (int k = 0; k < 2; ++k) {
      out.fu[s][k] = h.hf_u[k].transpose() * y;
      out.fp[s][k] = h.hf_p[k].transpose() * y;
      if (h.mass_varies) {
        out.bu[s][k] = h.hb_u[k].transpose() * y;
        out.bp[s][k] = h.hb_p[k].transpose() * y;
      }
    }
  }
}

Coloring color_columns(int n, const std::vector<std::pair<int, int>>& entries) {
  Coloring c;
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(entries.size() + std::size_t(n));
  for (const auto& [i, j] : entries) {
    if (i < 0 || i >= n || j < 0 || j >= n) SHIMMY_FAIL("sparsity entry ({}, {}) outside a {} x {} system", i, j, n, n);
    t.emplace_back(i, j, 1.0);
  }
  // The diagonal is always stored: shifted matrices J - s B and bordered systems need it.
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1.0);
  c.pattern.resize(n, n);
  c.pattern.setFromTriplets(t.begin(), t.end(), [](double, double) { return 1.0; });
  c.pattern.makeCompressed();
  // Greedy distance-2 colouring in natural order: a column takes the smallest colour not
  // used by any column sharing a row with it. Each row keeps the colours its columns took
  // as a bitset, so that a column's forbidden colours are the union of its rows' (the
  // nose gear's F_u, 206 columns of up to 131 entries a row: 0.05 ms instead of 1.7 by
  // visiting every column of every row).
  const std::size_t words = (static_cast<std::size_t>(n) + 63) / 64;
  std::vector<std::uint64_t> used(static_cast<std::size_t>(n) * words, 0), forbidden(words);
  c.color_of_column.assign(n, -1);
  for (int j = 0; j < n; ++j) {
    std::fill(forbidden.begin(), forbidden.end(), 0);
    for (SparseMatrix::InnerIterator it(c.pattern, j); it; ++it) {
      const std::uint64_t* row = &used[static_cast<std::size_t>(it.row()) * words];
      for (std::size_t w = 0; w < words; ++w) forbidden[w] |= row[w];
    }
    std::size_t w = 0;
    while (forbidden[w] == ~std::uint64_t{0}) ++w;  // a free colour exists: at most n are used
    const int color = static_cast<int>(64 * w) + std::countr_one(forbidden[w]);
    for (SparseMatrix::InnerIterator it(c.pattern, j); it; ++it)
      used[static_cast<std::size_t>(it.row()) * words + w] |= std::uint64_t{1} << (color % 64);
    c.color_of_column[j] = color;
    c.colors = std::max(c.colors, color + 1);
  }
  return c;
}

}  // namespace shimmy::analyse
