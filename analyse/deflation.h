#pragma once
/// \file Finite eigenvalues of a descriptor pencil in Hessenberg form, with the infinite
/// ones deflated exactly instead of discarded after the fact.
///
/// A constrained mechanical model B u' = F(u) linearised at an equilibrium has the pencil
///     [ B11 0 ] [y']   [ J11 J12 ] [y]
///     [ 0   0 ] [a'] = [ J21 0   ] [a]      (y: positions, velocities, tire states;
///                                            a: multipliers; rows 2: constraints),
/// with B11 regular. Its infinite eigenvalues form Jordan blocks of size 2 (Euler
/// normalisation, index 2) and 3 (joints, index 3); round-off perturbs a block of size 3
/// by eps^(1/3), so shift-invert or QZ on the whole pencil gives "finite" eigenvalues of
/// 1e4-1e5 rad/s that mix with the structural modes and can show positive real parts.
/// Here the hidden constraints are found instead: with A = B11^-1 J11, E = B11^-1 J12,
/// C = J21,
///   C y = 0,   C A y + C E a = 0  (the part U2 of the rows that C E does not reach is a
///                                  new constraint C2 y = U2^T C A y = 0),
///   C2 A y + C2 E a = 0,
/// which together fix a = Lambda y and confine y to S = null([C; C2]). The finite
/// eigenvalues are those of (A + E Lambda) on S: an ordinary eigenproblem of size
/// dim S = n_y - 2 m + rank(C E), which is the model's count of independent states.
///
/// Algebraic unknowns that are not multipliers (the coordinate s of a point-on-curve
/// joint) make J22 nonzero; the part of them that J22 determines is eliminated first
/// (a = fixed y + basis a2 from the SVD of J22), which leaves a Hessenberg pencil in a2.

#include "analyse/system.h"

#include <optional>

namespace shimmy::analyse {

struct DeflatedSpectrum {
  CVector values;   // the finite eigenvalues, unsorted
  CMatrix vectors;  // n x values.size() eigenvectors of the full pencil, when asked
};

/// Deflates the pencil (J, B) if it has the structure above (B's zero rows and zero
/// columns equal in number, B11 regular, J22 of rank below their number, the hidden
/// constraints of full rank); empty otherwise, so that the caller falls back to
/// shift-invert. A is balanced (a diagonal similarity in powers of two) before S is taken,
/// so that the eigenvalues carry round-off of their own size, not of the largest stiffness.
[[nodiscard]] std::optional<DeflatedSpectrum> deflate_hessenberg(const Matrix& j, const Matrix& b, bool vectors);

}  // namespace shimmy::analyse
