#include "kinefit/ik/frame_solver.h"

namespace kinefit {

std::string_view ToString(Termination t) {
  switch (t) {
    case Termination::kConverged: return "converged";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kBudgetExceeded: return "budget_exceeded";
    case Termination::kStepTooSmall: return "step_too_small";
    case Termination::kFailed: return "failed";
  }
  return "?";
}

}  // namespace kinefit
