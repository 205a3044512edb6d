#include "reduce/sparse_cholesky.h"

#include "io/check.h"
#include "io/memory.h"
#include "io/progress.h"
#include "reduce/blas.h"

#include <fmt/format.h>
#include <Eigen/CholmodSupport>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace shimmy::reduce {
namespace {

/// Columns per panel of the compact factor: a panel keeps the upper triangle of its own
/// diagonal block only, so wider panels waste more and narrower ones make more BLAS calls.
/// On the 290k-DOF block, L takes 1440 / 1450 / 1467 / 1488 MiB with panels of 16 / 32 /
/// 64 / 128 columns (1661 MiB as CHOLMOD stores it), and the solves take the same time
/// within the run-to-run spread.
constexpr int k_panel = 32;

/// RowMatrix: the right-hand sides of the triangular solves, one row per unknown, so that
/// gathering a row of all of them reads one cache line.
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The rows of b in the factor's order: row k of the result is row perm[k] of b.
template <class Out, class In>
Out to_factor_order(const Eigen::MatrixBase<In>& b, const std::vector<int>& perm) {
  Out out(b.rows(), b.cols());
  for (Index k = 0; k < b.rows(); ++k) out.row(k) = b.row(perm[static_cast<std::size_t>(k)]);
  return out;
}

/// The inverse: row perm[k] of the result is row k of y.
template <class In>
Matrix from_factor_order(const Eigen::MatrixBase<In>& y, const std::vector<int>& perm) {
  Matrix x(y.rows(), y.cols());
  for (Index k = 0; k < y.rows(); ++k) x.row(perm[static_cast<std::size_t>(k)]) = y.row(k);
  return x;
}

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

/// tril(P A P^T) of the symmetric matrix whose lower triangle is `lower`, where row k of the
/// result is row perm[k] of A; columns sorted. Two counting passes: the rows of the result
/// first (unsorted within a row), then their transpose, which sorts every column.
SparseMatrix permuted_lower(const SparseMatrix& lower, const std::vector<int>& perm) {
  const Index n = lower.rows();
  std::vector<int> position(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k)
    position[static_cast<std::size_t>(perm[static_cast<std::size_t>(k)])] = static_cast<int>(k);
  const auto nnz = static_cast<std::size_t>(lower.nonZeros());
  std::vector<int> row_start(static_cast<std::size_t>(n) + 1, 0);
  auto each = [&](auto&& f) {
    for (Index c = 0; c < n; ++c) {
      const int pc = position[static_cast<std::size_t>(c)];
      for (SparseMatrix::InnerIterator it(lower, c); it; ++it) {
        const int pr = position[static_cast<std::size_t>(it.row())];
        f(std::max(pr, pc), std::min(pr, pc), it.value());
      }
    }
  };
  each([&](int r, int, double) { ++row_start[static_cast<std::size_t>(r) + 1]; });
  for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) row_start[k + 1] += row_start[k];
  std::vector<int> row_cols(nnz);
  std::vector<double> row_values(nnz);
  {
    std::vector<int> at(row_start.begin(), row_start.end() - 1);
    each([&](int r, int c, double v) {
      const auto slot = static_cast<std::size_t>(at[static_cast<std::size_t>(r)]++);
      row_cols[slot] = c;
      row_values[slot] = v;
    });
  }
  SparseMatrix out(n, n);
  out.resizeNonZeros(static_cast<Index>(nnz));
  int* outer = out.outerIndexPtr();
  std::fill(outer, outer + n + 1, 0);
  for (int c : row_cols) ++outer[c + 1];
  for (Index k = 0; k < n; ++k) outer[k + 1] += outer[k];
  std::vector<int> at(outer, outer + n);
  for (Index r = 0; r < n; ++r) {
    for (int k = row_start[static_cast<std::size_t>(r)]; k < row_start[static_cast<std::size_t>(r) + 1]; ++k) {
      const int slot = at[static_cast<std::size_t>(row_cols[static_cast<std::size_t>(k)])]++;
      out.innerIndexPtr()[slot] = static_cast<int>(r);
      out.valuePtr()[slot] = row_values[static_cast<std::size_t>(k)];
    }
  }
  return out;
}

/// CHOLMOD's supernodal L without the upper triangles of the diagonal blocks.
///
/// CHOLMOD stores supernode s (columns super[s] .. super[s+1]-1, its m row indices in
/// s_rows[pi[s] ..]) as the full m x k column-major rectangle, the upper triangle of its
/// k x k diagonal block unused: 1661 MiB for 1396 MiB of nonzeros on the 290k-DOF block.
/// Here its columns are cut into panels of up to k_panel columns, panel [j0, j1) stored as
/// the (m - j0) x (j1 - j0) rectangle of rows j0 .. m-1. Each column moves to an address at
/// or below its old one, so the factor is compacted in place, front to back, and shrunk.
/// The solves are those of CHOLMOD (gather a supernode's rows, a triangular solve and a
/// product per panel, scatter), on right-hand sides stored by rows.
class CompactFactor {
 public:
  CompactFactor() = default;
  CompactFactor(const CompactFactor&) = delete;
  CompactFactor& operator=(const CompactFactor&) = delete;
  ~CompactFactor() { std::free(x_); }

  /// Takes over L's values (L keeps its structure, which this reads: do not free L first).
  void take(cholmod_factor& l) {
    super_ = static_cast<const int*>(l.super);
    pi_ = static_cast<const int*>(l.pi);
    rows_ = static_cast<const int*>(l.s);
    n_super_ = static_cast<int>(l.nsuper);
    const int* px = static_cast<const int*>(l.px);
    auto* x = static_cast<double*>(l.x);
    start_.resize(static_cast<std::size_t>(n_super_) + 1);
    std::int64_t at = 0;
    for (int s = 0; s < n_super_; ++s) {
      const int k = super_[s + 1] - super_[s];
      const int m = pi_[s + 1] - pi_[s];
      max_rows_ = std::max(max_rows_, m);
      start_[static_cast<std::size_t>(s)] = at;
      for (int j0 = 0; j0 < k; j0 += k_panel) {
        const int j1 = std::min(k, j0 + k_panel);
        for (int j = j0; j < j1; ++j) {
          // At or below its source, and ending below the next column's: memmove is safe.
          std::memmove(x + at, x + px[s] + static_cast<std::int64_t>(j) * m + j0,
                       sizeof(double) * static_cast<std::size_t>(m - j0));
          at += m - j0;
        }
      }
    }
    start_[static_cast<std::size_t>(n_super_)] = at;
    void* shrunk = std::realloc(x, sizeof(double) * static_cast<std::size_t>(std::max<std::int64_t>(at, 1)));
    x_ = shrunk != nullptr ? static_cast<double*>(shrunk) : x;
    l.x = nullptr;  // ours now; CHOLMOD frees only the structure
    l.xsize = 0;
    values_ = at;
  }

  [[nodiscard]] bool holds_values() const { return x_ != nullptr; }
  [[nodiscard]] double megabytes() const { return static_cast<double>(values_) * 8.0 / (1024.0 * 1024.0); }

  /// b := L^-1 b for the r right-hand sides stored by rows in b (factor order).
  void forward(RowMatrix& b) const {
    const int r = static_cast<int>(b.cols());
    if (r == 0) return;  // (BLAS refuses a leading dimension of 0)
    RowMatrix w(max_rows_, r);
    for (int s = 0; s < n_super_; ++s) {
      const int k = super_[s + 1] - super_[s];
      const int m = pi_[s + 1] - pi_[s];
      const int* rows = rows_ + pi_[s];
      gather(s, b, w);
      const double* l = x_ + start_[static_cast<std::size_t>(s)];
      for (int j0 = 0; j0 < k; j0 += k_panel) {
        const int wd = std::min(k, j0 + k_panel) - j0;
        const int mp = m - j0;
        const int below = mp - wd;
        double* wp = w.data() + static_cast<std::ptrdiff_t>(j0) * r;
        double* wb = w.data() + static_cast<std::ptrdiff_t>(j0 + wd) * r;
        if (r == 1) {  // level 2: BLAS-3 with one row runs at a fraction of the bandwidth
          dtrsv_("L", "N", "N", &wd, l, &mp, wp, &k_inc);
          if (below > 0) dgemv_("N", &below, &wd, &k_minus_one, l + wd, &mp, wp, &k_inc, &k_one, wb, &k_inc);
        } else {
          // w_p^T := w_p^T L_pp^-T, then w_below^T -= w_p^T L_below^T
          dtrsm_("R", "L", "T", "N", &r, &wd, &k_one, l, &mp, wp, &r);
          if (below > 0) dgemm_("N", "T", &r, &below, &wd, &k_minus_one, wp, &r, l + wd, &mp, &k_one, wb, &r);
        }
        l += static_cast<std::ptrdiff_t>(mp) * wd;
      }
      b.middleRows(super_[s], k) = w.topRows(k);
      for (int i = k; i < m; ++i) b.row(rows[i]) = w.row(i);
    }
  }

  /// b := L^-T b.
  void backward(RowMatrix& b) const {
    const int r = static_cast<int>(b.cols());
    if (r == 0) return;
    RowMatrix w(max_rows_, r);
    std::vector<const double*> panel;
    for (int s = n_super_ - 1; s >= 0; --s) {
      const int k = super_[s + 1] - super_[s];
      const int m = pi_[s + 1] - pi_[s];
      gather(s, b, w);
      panel.clear();
      const double* l = x_ + start_[static_cast<std::size_t>(s)];
      for (int j0 = 0; j0 < k; j0 += k_panel) {
        panel.push_back(l);
        l += static_cast<std::ptrdiff_t>(m - j0) * (std::min(k, j0 + k_panel) - j0);
      }
      for (int p = static_cast<int>(panel.size()) - 1; p >= 0; --p) {
        const int j0 = p * k_panel;
        const int wd = std::min(k, j0 + k_panel) - j0;
        const int mp = m - j0;
        const int below = mp - wd;
        const double* lp = panel[static_cast<std::size_t>(p)];
        double* wp = w.data() + static_cast<std::ptrdiff_t>(j0) * r;
        const double* wb = w.data() + static_cast<std::ptrdiff_t>(j0 + wd) * r;
        if (r == 1) {
          if (below > 0) dgemv_("T", &below, &wd, &k_minus_one, lp + wd, &mp, wb, &k_inc, &k_one, wp, &k_inc);
          dtrsv_("L", "T", "N", &wd, lp, &mp, wp, &k_inc);
        } else {
          // w_p^T -= w_below^T L_below, then w_p^T := w_p^T L_pp^-1
          if (below > 0) dgemm_("N", "N", &r, &wd, &below, &k_minus_one, wb, &r, lp + wd, &mp, &k_one, wp, &r);
          dtrsm_("R", "L", "N", "N", &r, &wd, &k_one, lp, &mp, wp, &r);
        }
      }
      b.middleRows(super_[s], k) = w.topRows(k);
    }
  }

 private:
  /// w's first m rows := b's rows of supernode s (its k columns first, then the rows below).
  void gather(int s, const RowMatrix& b, RowMatrix& w) const {
    const int k = super_[s + 1] - super_[s];
    const int* rows = rows_ + pi_[s];
    w.topRows(k) = b.middleRows(super_[s], k);
    for (int i = k; i < pi_[s + 1] - pi_[s]; ++i) w.row(i) = b.row(rows[i]);
  }

  static constexpr double k_one = 1.0;
  static constexpr double k_minus_one = -1.0;
  static constexpr int k_inc = 1;
  const int* super_ = nullptr;
  const int* pi_ = nullptr;
  const int* rows_ = nullptr;
  int n_super_ = 0;
  int max_rows_ = 0;
  std::vector<std::int64_t> start_;
  double* x_ = nullptr;
  std::int64_t values_ = 0;
};

}  // namespace

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  CompactFactor compact;  ///< L's values, for the supernodal LL^T (CHOLMOD's L keeps the structure)
  Index n = 0;
  double flops = 0.0;
  double nonzeros = 0.0;
  std::vector<int> perm;  ///< row k of the factored matrix is row perm[k] of the caller's
  Impl() {
    cholmod_start(&common);
    common.print = 0;  // failures are reported by the caller, with context
    common.supernodal = CHOLMOD_SUPERNODAL;
  }
  ~Impl() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
  void check(const char* what) const {
    if (common.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    if (common.status < CHOLMOD_OK) throw std::runtime_error(std::string("CHOLMOD: ") + what + " failed");
  }
};

SparseCholesky::SparseCholesky(const SparseMatrix& lower, std::span<const Index> group, Factorization kind)
    : impl_(std::make_unique<Impl>()) {
  factorize(lower, nullptr, group, kind);
}

SparseCholesky::SparseCholesky(SparseMatrix&& lower, std::span<const Index> group, Factorization kind)
    : impl_(std::make_unique<Impl>()) {
  factorize(lower, &lower, group, kind);
}

void SparseCholesky::factorize(const SparseMatrix& lower, SparseMatrix* release, std::span<const Index> group,
                               Factorization kind) {
  io::StepLog steps("factor");
  auto& c = impl_->common;
  const Index n = lower.rows();
  impl_->n = n;
  cholmod_sparse a = Eigen::viewAsCholmod(const_cast<SparseMatrix&>(lower));  // read only
  a.stype = -1;  // the lower triangle of a symmetric matrix

  // 1. Nested dissection (METIS) of the group graph, expanded to the rows of each group.
  std::vector<Index> identity;
  if (group.empty()) {
    identity.resize(static_cast<std::size_t>(n));
    for (Index k = 0; k < n; ++k) identity[static_cast<std::size_t>(k)] = k;
    group = identity;
  }
  const int n_groups = n == 0 ? 0 : static_cast<int>(*std::max_element(group.begin(), group.end()) + 1);
  Graph g = group_graph(lower, group, n_groups);
  steps.lap("node graph");
  std::vector<int> group_order(static_cast<std::size_t>(n_groups));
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
  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_METIS;
  if (n_groups > 0 && !cholmod_metis(&gs, nullptr, 0, 1, group_order.data(), &c)) {
    throw std::runtime_error("CHOLMOD: METIS ordering of the node graph failed");
  }
  g = Graph{};
  std::vector<int> first(static_cast<std::size_t>(n_groups) + 1, 0);
  for (Index k = 0; k < n; ++k) ++first[static_cast<std::size_t>(group[static_cast<std::size_t>(k)]) + 1];
  for (std::size_t k = 0; k < static_cast<std::size_t>(n_groups); ++k) first[k + 1] += first[k];
  std::vector<int> members(static_cast<std::size_t>(n));
  {
    std::vector<int> at(first.begin(), first.end() - 1);
    for (Index k = 0; k < n; ++k)
      members[static_cast<std::size_t>(at[static_cast<std::size_t>(group[static_cast<std::size_t>(k)])]++)] =
          static_cast<int>(k);
  }
  std::vector<int> perm;
  perm.reserve(static_cast<std::size_t>(n));
  for (int gi : group_order) {
    for (int k = first[static_cast<std::size_t>(gi)]; k < first[static_cast<std::size_t>(gi) + 1]; ++k)
      perm.push_back(members[static_cast<std::size_t>(k)]);
  }
  steps.lap("METIS on the node graph");

  // 2. CHOLMOD's postorder of the elimination tree (a simplicial analysis suffices), then
  //    the matrix itself in the final order. Factoring that one in its natural order spares
  //    CHOLMOD's two permuted copies of the input, and the caller's matrix (when given as
  //    an rvalue) leaves memory before the factorisation: one matrix instead of three.
  c.nmethods = 1;
  c.method[0].ordering = CHOLMOD_GIVEN;
  c.postorder = 1;
  c.supernodal = CHOLMOD_SIMPLICIAL;
  {
    cholmod_factor* order = cholmod_analyze_p(&a, perm.data(), nullptr, 0, &c);
    if (order == nullptr) impl_->check("symbolic analysis");
    const int* p = static_cast<const int*>(order->Perm);
    impl_->perm.assign(p, p + n);
    cholmod_free_factor(&order, &c);
  }
  perm = {};
  SparseMatrix permuted = permuted_lower(lower, impl_->perm);
  if (release != nullptr) SparseMatrix().swap(*release);  // swap: assignment would keep the storage
  steps.lap("postorder, permuted copy");
  cholmod_sparse s = Eigen::viewAsCholmod(permuted);
  s.stype = -1;
  c.method[0].ordering = CHOLMOD_NATURAL;
  c.postorder = 0;
  c.supernodal = kind == Factorization::llt ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  if (kind == Factorization::ldlt) c.final_ll = 0;
  impl_->factor = cholmod_analyze(&s, &c);
  if (impl_->factor == nullptr) impl_->check("symbolic analysis");
  impl_->flops = c.fl;
  impl_->nonzeros = c.lnz;
  steps.lap("symbolic");

  // 3. Numerical factorisation. The factor is larger than any block freed so far (K, M and
  //    the caller's K_ii): their pages go back to the kernel first.
  io::release_free_memory();
  cholmod_factorize(&s, impl_->factor, &c);
  if (c.status == CHOLMOD_NOT_POSDEF || (c.status >= CHOLMOD_OK && impl_->factor->minor < impl_->factor->n)) {
    const auto minor = impl_->factor->minor;
    const int* p = static_cast<const int*>(impl_->factor->Perm);  // identity unless CHOLMOD reordered
    throw NotPositiveDefinite{
        minor < impl_->factor->n ? static_cast<Index>(impl_->perm[static_cast<std::size_t>(p[minor])]) : -1};
  }
  impl_->check("numerical factorisation");
  steps.lap("numeric");
  if (impl_->factor->is_super) {
    const double before = factor_megabytes();
    impl_->compact.take(*impl_->factor);
    io::release_free_memory();
    steps.lap(fmt::format("compact factor ({:.0f} -> {:.0f} MiB)", before, factor_megabytes()));
  }
}

SparseCholesky::~SparseCholesky() = default;

Index SparseCholesky::negative_pivots() const {
  const cholmod_factor& f = *impl_->factor;
  if (f.is_super || f.is_ll) return 0;  // L L^T: positive definite
  // Simplicial L D L^T: the first entry of column j is D_jj (L's unit diagonal not stored).
  const int* p = static_cast<const int*>(f.p);
  const double* x = static_cast<const double*>(f.x);
  Index negative = 0;
  for (std::size_t j = 0; j < f.n; ++j) negative += x[p[j]] < 0.0 ? 1 : 0;
  return negative;
}

Matrix SparseCholesky::solve_lower(const Matrix& b) const {
  SHIMMY_CHECK(impl_->compact.holds_values(), "SparseCholesky::solve_lower: only for the supernodal LL^T factor");
  auto pb = to_factor_order<RowMatrix>(b, impl_->perm);
  impl_->compact.forward(pb);
  return pb;
}

Matrix SparseCholesky::solve_upper(const Matrix& y) const {
  SHIMMY_CHECK(impl_->compact.holds_values(), "SparseCholesky::solve_upper: only for the supernodal LL^T factor");
  RowMatrix py = y;
  impl_->compact.backward(py);
  return from_factor_order(py, impl_->perm);
}

Matrix SparseCholesky::solve(const Matrix& b) const {
  if (b.cols() == 0) return b;  // (no mode below --max-frequency, say)
  const auto& perm = impl_->perm;
  if (impl_->compact.holds_values()) {
    auto pb = to_factor_order<RowMatrix>(b, perm);
    impl_->compact.forward(pb);
    impl_->compact.backward(pb);
    return from_factor_order(pb, perm);
  }
  auto& c = impl_->common;
  Matrix pb = to_factor_order<Matrix>(b, perm);
  cholmod_dense rhs = Eigen::viewAsCholmod(pb);
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, impl_->factor, &rhs, &c);
  if (x == nullptr) {
    if (c.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    throw std::runtime_error("CHOLMOD: solve failed");
  }
  Matrix out = from_factor_order(Eigen::Map<const Matrix>(static_cast<const double*>(x->x), b.rows(), b.cols()), perm);
  cholmod_free_dense(&x, &c);
  return out;
}

Index SparseCholesky::rows() const { return impl_->n; }
double SparseCholesky::factor_flops() const { return impl_->flops; }
double SparseCholesky::factor_nonzeros() const { return impl_->nonzeros; }
double SparseCholesky::factor_megabytes() const {
  if (impl_->compact.holds_values()) return impl_->compact.megabytes();
  return static_cast<double>(impl_->factor->xsize) * 8.0 / (1024.0 * 1024.0);
}

}  // namespace shimmy::reduce
