// Per-sensor weights and robust-loss choices from a YAML file (docs/formats.md):
//   default: {position_sigma_mm: 1, orientation_sigma_deg: 1}
//   robust: {loss: huber, scale_sigmas: 10, sensors: [LFoot1, LFoot2]}   # sensors: optional
//   sensors:
//     LFoot2: {position_sigma_mm: 5}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "kinefit/ik/lm_solver.h"
#include "kinefit/model/model.h"

namespace kinefit {

// Applies the file to `options` (per-sensor σ vectors sized for `model`). Errors name
// the file and line: unknown sensor (with close matches), unknown key, non-positive σ.
void ApplyWeightsFile(const std::filesystem::path& path, const Model& model, LmOptions& options);
// The same for the file's text (`file` names it in messages; the fuzz target's entry).
void ApplyWeightsYaml(std::string_view text, const std::string& file, const Model& model, LmOptions& options);

// "huber" | "cauchy" | "none"
RobustLoss ParseRobustLoss(const std::string& name);

}  // namespace kinefit
