// Names of the engine's special points and stop reasons. The engine's jobs have their own
// files: equilibrium_branch.cpp (branches and detection), location.cpp (location and the
// Lyapunov coefficient), curves.cpp (two-parameter curves), detection.h (what they share).
#include "analyse/bifurcation.h"

namespace shimmy::analyse {

const char* label(PointType type) {
  switch (type) {
    case PointType::hopf:
      return "HB";
    case PointType::fold:
      return "LP";
    case PointType::branch_point:
      return "BP";
    case PointType::bogdanov_takens:
      return "BT";
    case PointType::bautin:
      return "GH";
    case PointType::zero_hopf:
      return "ZH";
    case PointType::cusp_or_unclassified:
      return "??";
  }
  return "??";
}

const char* describe(StopReason reason) {
  switch (reason) {
    case StopReason::none:
      return "not stopped";
    case StopReason::parameter_bound:
      return "parameter bound";
    case StopReason::maximum_points:
      return "maximum number of points";
    case StopReason::step_below_minimum:
      return "step size below the minimum";
    case StopReason::user_event:
      return "user event";
    case StopReason::bogdanov_takens:
      return "Bogdanov-Takens point";
    case StopReason::bogdanov_takens_unlocated:
      return "Hopf frequency vanished; Bogdanov-Takens point not located";
  }
  return "not stopped";
}

StopReason stop_reason_from(std::string_view words) {
  for (StopReason r : {StopReason::parameter_bound, StopReason::maximum_points, StopReason::step_below_minimum,
                       StopReason::user_event, StopReason::bogdanov_takens, StopReason::bogdanov_takens_unlocated})
    if (words == describe(r)) return r;
  return StopReason::none;
}

const char* describe(PointType type) {
  switch (type) {
    case PointType::hopf:
      return "Hopf";
    case PointType::fold:
      return "fold";
    case PointType::branch_point:
      return "branch point";
    case PointType::bogdanov_takens:
      return "Bogdanov-Takens";
    case PointType::bautin:
      return "Bautin (generalized Hopf)";
    case PointType::zero_hopf:
      return "zero-Hopf";
    case PointType::cusp_or_unclassified:
      return "unclassified";
  }
  return "unclassified";
}

}  // namespace shimmy::analyse
