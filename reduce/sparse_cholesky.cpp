#include "reduce/sparse_cholesky.h"

#include <Eigen/CholmodSupport>

#include <algorithm>
#include <new>
#include <stdexcept>
#include <vector>

namespace shimmy::reduce {
namespace {

/// Lower triangle (no diagonal) of the group graph of `lower`, in CSC.
struct Graph {
  std::vector<int> outer, inner;
};
Graph group_graph(const SparseMatrix& lower, std::span<const Index> group, int n_groups) {
  // Two counting passes: every entry between two groups is filed under the smaller group,
  // then each column is sorted and made unique (an edge between two nodes appears 9 times).
  Graph g;
  g.outer.assign(static_cast<std::size_t>(n_groups) + 1, 0);
  auto each_edge = [&](auto&& f) {
    for (Index c = 0; c < lower.outerSize(); ++c) {
      const Index gc = group[static_cast<std::size_t>(c)];
      for (SparseMatrix::InnerIterator it(lower, c); it; ++it) {
        const Index gr = group[static_cast<std::size_t>(it.row())];
        if (gr != gc) f(static_cast<int>(std::min(gr, gc)), static_cast<int>(std::max(gr, gc)));
      }
    }
  };
  each_edge([&](int col, int) { ++g.outer[static_cast<std::size_t>(col) + 1]; });
  for (std::size_t k = 0; k < static_cast<std::size_t>(n_groups); ++k) g.outer[k + 1] += g.outer[k];
  std::vector<int> fill(g.outer.begin(), g.outer.end() - 1);
  std::vector<int> raw(static_cast<std::size_t>(g.outer.back()));
  each_edge([&](int col, int row) { raw[static_cast<std::size_t>(fill[static_cast<std::size_t>(col)]++)] = row; });
  g.inner.reserve(raw.size() / 8);
  int begin = 0;
  for (std::size_t col = 0; col < static_cast<std::size_t>(n_groups); ++col) {
    const int end = g.outer[col + 1];
    std::sort(raw.begin() + begin, raw.begin() + end);
    const auto last = std::unique(raw.begin() + begin, raw.begin() + end);
    g.outer[col] = static_cast<int>(g.inner.size());
    g.inner.insert(g.inner.end(), raw.begin() + begin, last);
    begin = end;
  }
  g.outer[static_cast<std::size_t>(n_groups)] = static_cast<int>(g.inner.size());
  return g;
}

}  // namespace

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  Index n = 0;
  double flops = 0.0;
  Impl() {
    cholmod_start(&common);
    common.print = 0;  // failures are reported by the caller, with context
    common.supernodal = CHOLMOD_SUPERNODAL;
  }
  ~Impl() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
};

SparseCholesky::SparseCholesky(const SparseMatrix& lower, std::span<const Index> group, Factorization kind)
    : m_impl(std::make_unique<Impl>()) {
  auto& c = m_impl->common;
  if (kind == Factorization::ldlt) {
    c.supernodal = CHOLMOD_SIMPLICIAL;
    c.final_ll = 0;
  }
  const Index n = lower.rows();
  m_impl->n = n;
  cholmod_sparse a = Eigen::viewAsCholmod(lower);
  a.stype = -1;  // the lower triangle of a symmetric matrix

  // Nested dissection (METIS) of the group graph, expanded to the rows of each group.
  std::vector<Index> identity;
  if (group.empty()) {
    identity.resize(static_cast<std::size_t>(n));
    for (Index k = 0; k < n; ++k) identity[static_cast<std::size_t>(k)] = k;
    group = identity;
  }
  const int n_groups = n == 0 ? 0 : static_cast<int>(*std::max_element(group.begin(), group.end()) + 1);
  Graph g = group_graph(lower, group, n_groups);
  cholmod_sparse gs{};
  gs.nrow = gs.ncol = static_cast<std::size_t>(n_groups);
  gs.nzmax = g.inner.size();
  gs.p = g.outer.data();
  gs.i = g.inner.data();
  gs.stype = -1;
  gs.itype = CHOLMOD_INT;
  gs.xtype = CHOLMOD_PATTERN;
  gs.dtype = CHOLMOD_DOUBLE;
  gs.sorted = 1;
  gs.packed = 1;
  std::vector<int> group_order(static_cast<std::size_t>(n_groups));
  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_METIS;
  if (n_groups > 0 && !cholmod_metis(&gs, nullptr, 0, 1, group_order.data(), &c)) {
    throw std::runtime_error("CHOLMOD: METIS ordering of the node graph failed");
  }
  std::vector<int> first(static_cast<std::size_t>(n_groups) + 1, 0);
  for (Index k = 0; k < n; ++k) ++first[static_cast<std::size_t>(group[static_cast<std::size_t>(k)]) + 1];
  for (std::size_t k = 0; k < static_cast<std::size_t>(n_groups); ++k) first[k + 1] += first[k];
  std::vector<int> members(static_cast<std::size_t>(n));
  {
    std::vector<int> at(first.begin(), first.end() - 1);
    for (Index k = 0; k < n; ++k) members[static_cast<std::size_t>(at[static_cast<std::size_t>(group[static_cast<std::size_t>(k)])]++)] = static_cast<int>(k);
  }
  std::vector<int> perm;
  perm.reserve(static_cast<std::size_t>(n));
  for (int gi : group_order) {
    for (int k = first[static_cast<std::size_t>(gi)]; k < first[static_cast<std::size_t>(gi) + 1]; ++k) perm.push_back(members[static_cast<std::size_t>(k)]);
  }
  g = Graph{};

  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_GIVEN;
  c.postorder = 1;
  m_impl->factor = cholmod_analyze_p(&a, perm.data(), nullptr, 0, &c);
  if (m_impl->factor == nullptr) {
    if (c.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    throw std::runtime_error("CHOLMOD: symbolic analysis failed");
  }
  m_impl->flops = c.fl;
  cholmod_factorize(&a, m_impl->factor, &c);
  if (c.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  if (c.status == CHOLMOD_NOT_POSDEF || m_impl->factor->minor < m_impl->factor->n) {
    const auto minor = m_impl->factor->minor;
    const int* p = static_cast<const int*>(m_impl->factor->Perm);
    throw NotPositiveDefinite{minor < m_impl->factor->n ? static_cast<Index>(p[minor]) : -1};
  }
  if (c.status < CHOLMOD_OK) throw std::runtime_error("CHOLMOD: numerical factorisation failed");
}

SparseCholesky::~SparseCholesky() = default;

Matrix SparseCholesky::solve(const Matrix& b) const {
  auto& c = m_impl->common;
  cholmod_dense rhs = Eigen::viewAsCholmod(const_cast<Matrix&>(b));  // read only
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, m_impl->factor, &rhs, &c);
  if (x == nullptr) {
    if (c.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    throw std::runtime_error("CHOLMOD: solve failed");
  }
  Matrix out = Eigen::Map<const Matrix>(static_cast<const double*>(x->x), b.rows(), b.cols());
  cholmod_free_dense(&x, &c);
  return out;
}

Index SparseCholesky::rows() const { return m_impl->n; }
double SparseCholesky::factor_flops() const { return m_impl->flops; }
double SparseCholesky::factor_nonzeros() const { return m_impl->common.lnz; }
double SparseCholesky::factor_megabytes() const {
  return static_cast<double>(m_impl->factor->xsize) * 8.0 / (1024.0 * 1024.0);
}

}  // namespace shimmy::reduce
