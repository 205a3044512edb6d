#pragma once
/// \file The DOF budget of a multibody model in the form of REFERENCE.md section 5, and the
/// checks that go with it: redundant constraints (rank of Phi_q, reported by joint name)
/// and bodies left with free motion.

#include "assemble/multibody.h"

#include <string>
#include <vector>

namespace shimmy::assemble {

struct Budget {
  int bodies = 0;
  int body_coordinates = 0;  // bodies x 7 (position, Euler parameters)
  int modal_coordinates = 0;
  int extra_joint_coordinates = 0;
  int generalized = 0;
  int euler_constraints = 0;
  int joint_constraints = 0;
  int constraints = 0;
  int rank = 0;         // rank of the joint constraint Jacobian
  int independent = 0;  // generalized - Euler - rank
  int states = 0;       // 2 x independent
  int tire_states = 0;
  int independent_states = 0;
  std::vector<std::string> redundant;    // "joint 'x': 1 of 5 equations dependent on earlier joints"
  std::vector<std::string> free_motion;  // "body 'y' moves in the model's 1 free DOF" / "free-floating"
};

/// Evaluates the budget at state u (positions) and parameters p.
[[nodiscard]] Budget dof_budget(const Multibody& mb, std::span<const double> u, std::span<const double> p);
/// Only the budget's `redundant` list, at the cost of one rank test where no joint is
/// redundant (dof_budget's rank by joint and free motions take ten times as long: 1.1 ms
/// of each shimmy-analyse run on the nose gear).
[[nodiscard]] std::vector<std::string> redundant_joints(const Multibody& mb, std::span<const double> u,
                                                        std::span<const double> p);
/// The budget as the text block shimmy-assemble prints.
[[nodiscard]] std::string format_budget(const Budget& b);

}  // namespace shimmy::assemble
