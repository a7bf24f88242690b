// Virtual measurements (thesis 8.2): the model's body sensors moved along a reference
// motion by forward kinematics, with optional noise, dropouts, misplaced and missing
// sensors, all deterministic for a given seed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "kinefit/motion/measurements.h"
#include "kinefit/kinematics/clinical_angles.h"
#include "kinefit/synth/motion.h"

namespace kinefit {

struct Dropout {
  std::string sensor;
  double t_begin_s = 0.0, t_end_s = 0.0;  // samples with t in [t_begin_s, t_end_s] get quality 0
};

struct Misplacement {
  std::string sensor;
  Vec3 offset_m = Vec3::Zero();          // in the segment frame
  Vec3 rotation_rad = Vec3::Zero();      // Bryant 1-2-3, applied in the sensor frame
};

struct SynthOptions {
  double noise_position_m = 0.0;         // Gaussian σ per coordinate
  double noise_orientation_rad = 0.0;    // Gaussian σ per axis of a small rotation
  std::vector<Dropout> dropouts;
  std::vector<Misplacement> misplacements;  // the data no longer match the model's placement
  std::vector<std::string> without;      // sensors left out of the data entirely
  uint64_t seed = 1;
};

struct SynthResult {
  Measurements measurements;
  MotionCurves truth;                    // the exact motion (root pose, joint angles)
  std::vector<std::vector<Vec3>> joint_centres_world;  // [frame][joint]
  std::vector<std::string> warnings;
};

// Throws InputError for unknown sensor names (with close matches) or bad options.
SynthResult Synthesize(const Model& model, const MotionCurves& motion, const SynthOptions& options);

// Writes DIR/measurements.tsv, DIR/truth.mot, DIR/joint_centres.csv, DIR/model.yaml (the
// model the data were made with) and, when every sensor measures position only,
// DIR/markers.trc. truth.mot has the columns of `angles` (those of ik's joint_angles.mot,
// so that ik compares like with like). Returns the paths written.
std::vector<std::filesystem::path> WriteSynthOutputs(const std::filesystem::path& dir, const Model& model,
                                                     const SynthResult& result,
                                                     AngleConvention angles = AngleConvention::kClinical);

}  // namespace kinefit
