#pragma once
/// \file What a tire model sees of its contact point (REFERENCE.md section 4), and the shared
/// lateral-force law. A tire model (tires/*.h) says which slip relaxes, and may add a moment
/// that acts directly; the relaxation equations sigma Y' = |V_x| (Y(alpha) - Y),
/// sigma M' = |V_x| (M(alpha) - M) and the normal load are common to all (multibody.h).

#include "assemble/kinematics.h"

#include <cmath>

namespace shimmy::assemble {

template <typename T>
struct TireContact {
  V3<T> position, velocity;  // the contact marker's point, global
  V3<T> angular_velocity;    // of the contact marker's axes (its body's, and its modes'), global
  V3<T> runway_direction;    // unit, horizontal: the direction the runway moves
  V3<T> slip;                // the velocity that relaxes, relative to the runway (global)
};

/// The steady-state lateral force at slip angle alpha under the normal load fn: linear
/// (cornering stiffness c) for small angles, saturating at mu fn beyond
/// alpha_s = 2.5 mu fn / c, C1 between (the study's law), and vanishing with the load
/// squared when the tire is off its runway (a load under about 0.1 N).
template <typename T>
T lateral_force(const T& alpha, const T& fn, const T& c, const T& mu) {
  const T alpha_s = 2.5 * mu * fn / c;
  const T aa = mb::smooth_abs(alpha, 1e-6);
  if (mb::plain(alpha_s) < 1e-6) return c * alpha * (alpha_s / 1e-6) * (alpha_s / 1e-6);
  if (mb::plain(aa) < mb::plain(alpha_s))
    return c * alpha - 0.8 * c * alpha * aa / alpha_s + 0.2 * c * alpha * alpha * alpha / (alpha_s * alpha_s);
  return mu * fn * alpha / (aa + 1e-12);
}

}  // namespace shimmy::assemble
