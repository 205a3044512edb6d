#include "reduce/partition.h"

#include "io/check.h"

#include <algorithm>
#include <map>
#include <vector>

namespace shimmy::reduce {

using Sparse = SparseMatrix;

PartitionedMatrices partition(const mesh::FeModel& model, PartitionBlocks which) {
  const auto& coupling = model.coupling;
  const Index n_hat = coupling.n_independent();
  const auto n_b = static_cast<Index>(coupling.boundary.size());
  const Index n_i = n_hat - n_b;
  const bool want_k = which != PartitionBlocks::mass;
  const bool want_m = which != PartitionBlocks::stiffness;
  if ((want_k && model.matrices.stiffness.rows() != model.mesh.n_dofs()) ||
      (want_m && model.matrices.mass.rows() != model.mesh.n_dofs())) {
    SHIMMY_FAIL("reduce::partition: the model's K or M is not loaded");
  }
  // 1. The internal / boundary blocks of K_hat = T^T K T (and M_ii) without forming K_hat:
  //    FE DOFs that are independent map to one internal DOF each (in increasing order), so
  //    their block of K is copied column by column; only the few entries that touch a
  //    coupled DOF are expanded through the rows of T.
  std::vector<Index> local(static_cast<std::size_t>(n_hat), -1);
  std::vector<bool> boundary(static_cast<std::size_t>(n_hat), false);
  for (Index k = 0; k < n_b; ++k) {
    boundary[static_cast<std::size_t>(coupling.boundary[static_cast<std::size_t>(k)])] = true;
    local[static_cast<std::size_t>(coupling.boundary[static_cast<std::size_t>(k)])] = k;
  }
  std::vector<Index> internal;
  internal.reserve(static_cast<std::size_t>(n_i));
  for (Index d = 0; d < n_hat; ++d) {
    if (!boundary[static_cast<std::size_t>(d)]) {
      local[static_cast<std::size_t>(d)] = static_cast<Index>(internal.size());
      internal.push_back(d);
    }
  }
  const Index n_fe = model.mesh.n_dofs();
  std::vector<Index> simple(static_cast<std::size_t>(n_fe), -1);  // internal index of an uncoupled FE DOF
  for (std::size_t k = 0; k < coupling.free_fe_dofs.size(); ++k) {
    simple[static_cast<std::size_t>(coupling.free_fe_dofs[k])] = local[k];
  }
  const Eigen::SparseMatrix<double, Eigen::RowMajor, int> t_rows = coupling.T;
  std::vector<bool> is_long(static_cast<std::size_t>(n_fe), false);
  for (Index d = 0; d < n_fe; ++d)
    is_long[static_cast<std::size_t>(d)] = t_rows.outerIndexPtr()[d + 1] - t_rows.outerIndexPtr()[d] > 8;
  auto split = [&](const Sparse& a, Sparse& ii, Sparse& ib, Matrix& bb) {
    // Pass 1: the entries that touch a coupled DOF, expanded through the rows of T (a few,
    // near the interfaces), and the count of direct entries (uncoupled rows and columns,
    // lower triangle) per column.
    std::vector<Triplet> t_ii;
    std::vector<Triplet> t_ib;
    bb = Matrix::Zero(n_b, n_b);
    auto emit = [&](Index hat_row, Index hat_col, double v) {
      const bool rb = boundary[static_cast<std::size_t>(hat_row)];
      const bool cb = boundary[static_cast<std::size_t>(hat_col)];
      const auto li = static_cast<int>(local[static_cast<std::size_t>(hat_row)]);
      const auto lj = static_cast<int>(local[static_cast<std::size_t>(hat_col)]);
      if (!rb && !cb && li >= lj) t_ii.emplace_back(li, lj, v);
      if (!rb && cb) t_ib.emplace_back(li, lj, v);
      if (rb && cb) bb(li, lj) += v;
    };
    // Entries between two "long" rows of T (RBE3 dependent DOFs, which spread over the whole
    // patch) are summed first and expanded once: the expansion is dense in the patch.
    std::map<std::pair<Index, Index>, double> long_long;
    std::vector<int> patch_rows;  // internal DOFs of the dense patch block, ascending
    std::vector<Index> patch_slot;
    std::vector<int> patch_pos(static_cast<std::size_t>(n_i), -1);
    Matrix patch;
    std::vector<int> count(static_cast<std::size_t>(n_i) + 1, 0);
    for (Index c = 0; c < n_fe; ++c) {
      const Index sc = simple[static_cast<std::size_t>(c)];
      for (Sparse::InnerIterator it(a, c); it; ++it) {
        const Index r = it.row();
        const Index sr = simple[static_cast<std::size_t>(r)];
        if (sc >= 0 && sr >= 0) {
          if (sr >= sc) ++count[static_cast<std::size_t>(sc) + 1];
          continue;
        }
        if (is_long[static_cast<std::size_t>(r)] && is_long[static_cast<std::size_t>(c)]) {
          long_long[{r, c}] += it.value();
          continue;
        }
        for (decltype(t_rows)::InnerIterator tc(t_rows, c); tc; ++tc) {
          for (decltype(t_rows)::InnerIterator tr(t_rows, r); tr; ++tr)
            emit(tr.col(), tc.col(), tr.value() * it.value() * tc.value());
        }
      }
    }
    {
      // Sum t_r^T K_rc t_c over the long pairs as one dense block on the union of their
      // columns: block = U^T K_LL U, with U the long rows of T on those columns.
      std::map<Index, Index> long_index;  // FE DOF -> row of U
      std::map<Index, Index> slot;        // independent DOF -> column of U
      for (const auto& [rc, v] : long_long) {
        for (Index d : {rc.first, rc.second}) {
          long_index.emplace(d, 0);
          for (decltype(t_rows)::InnerIterator t(t_rows, d); t; ++t) slot.emplace(t.col(), 0);
        }
      }
      Index n_long = 0;
      for (auto& [d, k] : long_index) k = n_long++;
      Index n_slot = 0;
      std::vector<Index> hat_of;
      for (auto& [hat, k] : slot) {
        k = n_slot++;
        hat_of.push_back(hat);
      }
      Matrix u = Matrix::Zero(n_long, n_slot);
      for (const auto& [d, k] : long_index) {
        for (decltype(t_rows)::InnerIterator t(t_rows, d); t; ++t) u(k, slot[t.col()]) = t.value();
      }
      Matrix k_ll = Matrix::Zero(n_long, n_long);
      for (const auto& [rc, v] : long_long) k_ll(long_index[rc.first], long_index[rc.second]) += v;
      const Matrix block = u.transpose() * (k_ll * u);
      // Internal slots stay a dense block (ascending local index: `local` grows with the
      // independent DOF); entries with a boundary DOF go to K_ib and K_bb.
      for (Index k = 0; k < n_slot; ++k) {
        const Index hat = hat_of[static_cast<std::size_t>(k)];
        if (!boundary[static_cast<std::size_t>(hat)]) {
          patch_pos[static_cast<std::size_t>(local[static_cast<std::size_t>(hat)])] =
              static_cast<int>(patch_rows.size());
          patch_rows.push_back(static_cast<int>(local[static_cast<std::size_t>(hat)]));
          patch_slot.push_back(k);
        }
      }
      for (Index jj = 0; jj < n_slot; ++jj) {
        for (Index kk = 0; kk < n_slot; ++kk) {
          const Index hr = hat_of[static_cast<std::size_t>(kk)], hc = hat_of[static_cast<std::size_t>(jj)];
          const bool with_boundary = boundary[static_cast<std::size_t>(hr)] || boundary[static_cast<std::size_t>(hc)];
          if (with_boundary && block(kk, jj) != 0.0) emit(hr, hc, block(kk, jj));
        }
      }
      patch = block(patch_slot, patch_slot);
    }
    std::sort(t_ii.begin(), t_ii.end(), [](const Triplet& x, const Triplet& y) {
      return x.col() != y.col() ? x.col() < y.col() : x.row() < y.row();
    });
    for (const Triplet& t : t_ii) ++count[static_cast<std::size_t>(t.col()) + 1];
    const auto n_patch = static_cast<Index>(patch_rows.size());
    for (Index k = 0; k < n_patch; ++k)
      count[static_cast<std::size_t>(patch_rows[static_cast<std::size_t>(k)]) + 1] += static_cast<int>(n_patch - k);
    for (std::size_t j = 0; j < static_cast<std::size_t>(n_i); ++j) count[j + 1] += count[j];

    // Pass 2: K_ii written once, column by column, in its final storage: the direct entries
    // (already sorted: uncoupled FE DOFs are the first internal DOFs, in FE order) merged
    // with the expanded ones and the patch block's, equal rows summed.
    ii = Sparse(n_i, n_i);
    ii.resizeNonZeros(count.back());  // an upper bound: merged entries leave its tail untouched
    int* outer = ii.outerIndexPtr();
    int* inner = ii.innerIndexPtr();
    double* values = ii.valuePtr();
    int filled = 0;
    std::size_t next = 0;  // next expanded entry
    std::vector<int> direct_rows;
    std::vector<double> direct_values;
    auto merge_column = [&](Index j, int from) {
      const int pj = patch_pos[static_cast<std::size_t>(j)];
      auto expanded_here = [&] { return next < t_ii.size() && t_ii[next].col() == j; };
      if (!expanded_here() && pj < 0) return;
      direct_rows.assign(inner + from, inner + filled);
      direct_values.assign(values + from, values + filled);
      filled = from;
      auto push = [&](int row, double v) {
        if (filled > from && inner[filled - 1] == row) {
          values[filled - 1] += v;
        } else {
          inner[filled] = row;
          values[filled++] = v;
        }
      };
      constexpr int k_end = std::numeric_limits<int>::max();
      std::size_t d = 0;
      Index pk = pj < 0 ? n_patch : pj;
      while (true) {
        const int rd = d < direct_rows.size() ? direct_rows[d] : k_end;
        const int re = expanded_here() ? t_ii[next].row() : k_end;
        const int rp = pk < n_patch ? patch_rows[static_cast<std::size_t>(pk)] : k_end;
        const int r = std::min({rd, re, rp});
        if (r == k_end) break;
        if (rd == r) {
          push(r, direct_values[d++]);
        } else if (re == r) {
          push(r, t_ii[next++].value());
        } else {
          const double v = patch(pk++, pj);
          if (v != 0.0) push(r, v);
        }
      }
    };
    Index column = 0;
    for (Index c = 0; c < n_fe; ++c) {
      const Index sc = simple[static_cast<std::size_t>(c)];
      if (sc < 0) continue;
      // Uncoupled FE DOFs are the first internal DOFs, in FE order: column sc == column.
      outer[column] = filled;
      for (Sparse::InnerIterator it(a, c); it; ++it) {
        const Index sr = simple[static_cast<std::size_t>(it.row())];
        if (sr >= sc) {
          inner[filled] = static_cast<int>(sr);
          values[filled++] = it.value();
        }
      }
      merge_column(column, outer[column]);
      ++column;
    }
    for (; column < n_i; ++column) {
      outer[column] = filled;
      merge_column(column, filled);
    }
    outer[n_i] = filled;
    ii.data().resize(filled);
    ib.resize(n_i, n_b);
    ib.setFromTriplets(t_ib.begin(), t_ib.end());
  };
  PartitionedMatrices out;
  if (want_k) split(model.matrices.stiffness, out.k_ii, out.k_ib, out.k_bb);
  if (want_m) split(model.matrices.mass, out.m_ii, out.m_ib, out.m_bb);
  out.internal = std::move(internal);
  return out;
}

std::vector<Index> node_groups(const mesh::FeModel& model, const std::vector<Index>& internal) {
  const auto& free = model.coupling.free_fe_dofs;
  std::vector<Index> group(internal.size());
  Index next = model.mesh.n_nodes();  // master DOFs: a group each
  for (std::size_t k = 0; k < internal.size(); ++k) {
    const Index d = internal[k];
    group[k] = d < static_cast<Index>(free.size()) ? free[static_cast<std::size_t>(d)] / 3 : next++;
  }
  return group;
}

}  // namespace shimmy::reduce
