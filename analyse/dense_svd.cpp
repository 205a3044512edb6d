#include "analyse/dense_svd.h"

#include <Eigen/SVD>

namespace shimmy::analyse {

Svd full_svd(const Matrix& a, bool want_u, bool want_v) {
  const unsigned options =
      (want_u ? unsigned{Eigen::ComputeFullU} : 0u) | (want_v ? unsigned{Eigen::ComputeFullV} : 0u);
  Eigen::BDCSVD<Matrix> svd(a, options);
  Svd out;
  out.singular_values = svd.singularValues();
  if (want_u) out.u = svd.matrixU();
  if (want_v) out.v = svd.matrixV();
  return out;
}

}  // namespace shimmy::analyse
