// Checks that catch common lab mistakes which would otherwise give plausible-looking but
// wrong results (docs/reliability.md, "No silent wrong answers"): measurements in the
// wrong units, a wrong up axis, and a solve that never settles or misses its data by far
// more than the sensors' noise.
#pragma once

#include <string>
#include <vector>

#include "kinefit/ik/tracker.h"
#include "kinefit/ik/tracking.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// The checks below look at frames 0, k, 2k, ... with k this stride (at most about 200
// frames: the trial's typical posture, not every frame). Given exactly those frames they
// look at every one of them (fewer than 400), which lets a streamed run collect them.
std::size_t CheckedFrameStride(std::size_t num_frames);

// The data's scale against the model's: the median over frames of the markers' RMS
// distance from their centroid, divided by the same for the model's reference posture
// (same markers). 0 when no frame has 3 position samples the model also places.
double MarkerSpreadRatio(const Model& model, const Measurements& model_data);

// Throws InputError when the spread ratio says the positions are in other units than
// they were read in (outside 1/3 .. 3: no subject is three times the model's size),
// naming the likely units and what to do. `model_data` holds one column per model
// sensor (PrepareMeasurements).
void CheckUnits(const Model& model, const Measurements& model_data);

// The direction from the lowest markers of the reference posture (the feet) to the root
// segment's markers (the pelvis), averaged over frames, as a unit vector in kinefit's
// world; zero when no frame has both. Upright data give about +z. `reference_up`, when
// given, receives the same direction in the model's reference posture.
Vec3 MeasuredUpDirection(const Model& model, const Measurements& model_data, Vec3* reference_up = nullptr);

// A warning when the measured up direction is more than 45° from the model's (subject
// lying along a horizontal axis: y-up data without a map's data_frame) or points down
// (a z-down map on z-up data); empty when upright, not measurable, or the model is not
// upright in its reference posture.
std::string CheckUpAxis(const Model& model, const Measurements& model_data);

// Warnings about the solve as a whole: most frames stopped at the iteration cap (not in
// real-time mode, where the cap is the design), or the mean position error is far above
// the sensors' σ (more than `sigma_factor` times the median σ).
std::vector<std::string> CheckSolveQuality(const Model& model, const TrackingStats& stats, const TrackingOptions& options,
                                           double sigma_factor = 10.0);
std::vector<std::string> CheckSolveQuality(const Model& model, const TrackingResult& result, const TrackingOptions& options,
                                           double sigma_factor = 10.0);

}  // namespace kinefit
