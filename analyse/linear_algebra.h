#pragma once
/// \file The spectrum of the pencil (F_u, B): dense shift-invert Schur for small systems,
/// Spectra shift-invert Arnoldi for large ones; and the LU solves (lu_solver.h) they and
/// the rest of the engine use.

#include "analyse/lu_solver.h"
#include "analyse/system.h"

#include <memory>
#include <optional>

namespace shimmy::analyse {

/// Which eigenvalue method to use for stability.
enum class EigenMethod { automatic, dense, sparse };

struct EigenOptions {
  EigenMethod method = EigenMethod::automatic;
  /// Automatic: dense up to this dimension, sparse above (for sparse systems).
  int dense_limit = 200;
  /// Sparse: how many eigenvalues nearest the shift to compute (grown automatically when
  /// all of them are unstable).
  int sparse_count = 24;
  /// Shift of the shift-invert transformation.
  double shift = 0.0;
  /// Dense, no declared finite count: |nu| below this fraction of the largest is treated as
  /// an infinite eigenvalue (nu = 1/(lambda - shift)).
  double infinite_tolerance = 1e-7;
  /// An eigenvalue is neutral, neither stable nor unstable, when
  ///   |Re lambda| <= neutral_tolerance * max(|lambda|, 1e-4 rho),
  /// rho the largest |lambda| found: undamped modes, conservative (gyroscopic) pairs and
  /// the round-off of constraint eigenvalues then never flip the unstable count. A real
  /// crossing passes through the band and is counted once it has left it.
  double neutral_tolerance = 1e-8;
  bool vectors = false;
};

/// Finite eigenvalues of the pencil (J, B), sorted by decreasing real part.
struct Spectrum {
  CVector values;
  CMatrix vectors;            // columns match `values` when requested
  int unstable = 0;           // Re(lambda) above the neutral band (EigenOptions::neutral_tolerance)
  int unstable_complex = 0;   // of which Im(lambda) != 0 (each of a pair counted)
  int neutral = 0;            // |Re(lambda)| within the neutral band
  double neutral_band = 0.0;  // neutral_tolerance * 1e-4 rho: the band's floor
  bool complete = true;       // false when only the eigenvalues nearest the shift are known
  double radius = 0.0;        // sparse: all eigenvalues within this distance of the shift are in `values`
};

/// Whether lambda is neutral in spectrum s (see EigenOptions::neutral_tolerance).
[[nodiscard]] bool is_neutral(const Spectrum& s, Complex lambda, double neutral_tolerance);
[[nodiscard]] Spectrum pencil_spectrum(const SparseMatrix& j, const SparseMatrix& b, bool identity_mass,
                                       int finite_count, const EigenOptions& options);

/// J - s B as a dense complex matrix, in the leading block of a size x size zero matrix
/// (size > n leaves room for borders): the shifted pencils of the Hopf system and the
/// Lyapunov coefficient for dense factors, without complex sparse copies first.
[[nodiscard]] CMatrix dense_pencil(const SparseMatrix& j, const SparseMatrix& b, Complex s, int size);

/// The eigenvector of the pencil (J, B) for an eigenvalue `lambda` a spectrum without
/// vectors gave: two steps of inverse iteration z <- (J - sigma B)^-1 B z with sigma
/// lambda moved by 1e-8 |lambda| (so that the factors are regular while the eigenvector's
/// component grows by about the gap over 1e-8 |lambda| a step), from a fixed start with
/// every component nonzero. One complex factorisation, where the spectrum with vectors
/// costs a dense eigensolver with its vectors (on the nose gear, about a tenth of the time).
/// Unit 2-norm; empty when the factors are singular or the vector does not satisfy
/// J z = lambda B z to 1e-6 of each row's terms (a lambda that is not an eigenvalue of this
/// pencil).
[[nodiscard]] CVector pencil_eigenvector(const SparseMatrix& j, const SparseMatrix& b, Complex lambda, bool sparse);

/// Whether an n-dimensional system should use sparse linear algebra.
[[nodiscard]] inline bool use_sparse(const System& system, const EigenOptions& options) {
  if (options.method == EigenMethod::dense) return false;
  if (options.method == EigenMethod::sparse) return true;
  return system.is_sparse() && system.dimension() > options.dense_limit;
}

}  // namespace shimmy::analyse
