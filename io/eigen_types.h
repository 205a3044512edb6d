#pragma once
/// \file The one alias header for vector and matrix types used across shimmy.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include <cstdint>

namespace shimmy {

using Index = std::int64_t;
using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
/// Column-major sparse matrix (CSC, the form stored in HDF5). 32-bit indices halve the
/// index memory; they allow 2^31 stored entries, far beyond what a part needs.
using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using Triplet = Eigen::Triplet<double, int>;
/// 3 x n_nodes coordinates (column j is node j).
using Points = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using IndexVector = Eigen::Matrix<Index, Eigen::Dynamic, 1>;

}  // namespace shimmy
