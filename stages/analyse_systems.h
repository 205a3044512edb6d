#pragma once
/// \file The systems shimmy-analyse can run on: built-in textbook demos (`demo:ab`,
/// `demo:lorenz`, `demo:brusselator[:N]`, `demo:pendulum`, `demo:pendulum-dae`) and the
/// `model.h5` files that shimmy-assemble writes.

#include "analyse/system.h"

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace shimmy::stages {

struct LoadedSystem {
  std::unique_ptr<analyse::System> system;
  /// Builds the form to integrate in time (multibody: the GGL-stabilised index-2 form, whose
  /// states are `system`'s followed by the velocity multipliers), on demand: only `simulate`
  /// needs it, and its sparsity and colouring cost every other command a few ms. Empty:
  /// `system` itself is integrated.
  std::function<std::unique_ptr<analyse::System>()> simulation_system;
  std::vector<std::string> state_names;
  /// Units of the parameters (model.h5: as declared; demos: empty).
  std::vector<std::string> parameter_units;
  /// What each state moves (multibody: Multibody::motion_labels, empty for the states that
  /// are not a body's motion). Empty: every state is a motion, named by its state name.
  std::vector<std::string> motion_labels;
  /// Multibody: Multibody::euler_scalars. Empty: no state is an Euler parameter.
  std::vector<int> euler_scalars;
  /// Multibody models: (state, state of its rate) pairs that the simulation system adds
  /// (a point-on-curve coordinate s and its rate w_s in the GGL form), to start consistently.
  std::vector<std::pair<int, int>> simulation_rates;
  /// Multibody models: errors and warnings about an equilibrium outside the model's data
  /// (a spring curve's table, a tire's runway), as Multibody::check_point says them.
  std::function<void(const Vector& u, const Vector& p, std::vector<std::string>& errors,
                     std::vector<std::string>& warnings)>
      check_point;
  /// Multibody models: what is redundant among the joint constraints at (u, p), one line per
  /// joint ("joint 'x': 5 of its 5 equations depend on earlier joints"); empty when they are
  /// independent there. A model assembled with --allow-redundant has them.
  std::function<std::vector<std::string>(const Vector& u, const Vector& p)> redundant_constraints;
  /// Multibody models: the tires at zero slip at the equilibrium (u, p), where a Hopf point's
  /// l1 measures the rounding of the slip law's |alpha| (Multibody::tires_at_zero_slip).
  std::function<std::vector<std::string>(const Vector& u, const Vector& p)> tires_at_zero_slip;
  /// Whether state i may name a mode's dominant motion.
  [[nodiscard]] bool is_motion(int i) const { return motion_labels.empty() || !motion_labels.at(i).empty(); }
  /// A readable name of state i's motion ("fork rotation about z" for fork.e3), or its name.
  [[nodiscard]] std::string motion_label(int i) const {
    return motion_labels.empty() || motion_labels.at(i).empty() ? state_names.at(i) : motion_labels[i];
  }
  /// For an Euler parameter e1, e2 or e3 of a body: the state of its e0 (so that
  /// 2 atan2(e_k, e0) is the rotation about that axis); -1 for any other state.
  [[nodiscard]] int euler_scalar_of(int i) const { return euler_scalars.empty() ? -1 : euler_scalars.at(i); }
  /// The values each parameter may take (model.h5: its `min`/`max` and the keys bound to it,
  /// assemble::Parameter; demos: empty, any finite value), with the reason for each end.
  struct ParameterRange {
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
    std::string min_reason, max_reason;
  };
  std::vector<ParameterRange> parameter_ranges;
  /// InputError "<what>: parameter 'NAME' = v is below/above ... (reason)" unless parameter
  /// k may take v.
  void check_parameter(int k, double v, const std::string& what) const;
  analyse::Vector u0;  // starting guess for the equilibrium
  analyse::Vector p0;  // default parameter values
  std::string description;
};

/// Loads `spec`; InputError naming the spec and the known demos when it is not one.
[[nodiscard]] LoadedSystem load_system(const std::string& spec);

/// Applies "NAME=VALUE" settings; io::UsageError for an unknown name or a value that is not a
/// finite number, InputError for one outside the parameter's range.
void apply_settings(const LoadedSystem& ls, analyse::Vector& p, const std::vector<std::string>& settings);

/// The index of the parameter a command line names (`what`: "--parameter D", "--set b=1");
/// io::UsageError (exit 2) naming the system's parameters, with the one meant, where it has
/// none of that name.
[[nodiscard]] int named_parameter(const analyse::System& system, const std::string& name, const std::string& what);

[[nodiscard]] std::vector<std::string> demo_names();

/// The two kinds, each in a unit of its own (their AD instantiations are what the program's
/// compile time goes to): a demo by name (InputError for an unknown one), and a model.h5.
[[nodiscard]] LoadedSystem load_demo(const std::string& spec);
[[nodiscard]] LoadedSystem load_multibody(const std::string& path);

}  // namespace shimmy::stages
