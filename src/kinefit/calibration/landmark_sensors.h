// Markers placed only for the static calibration trial (medial knee and ankle markers,
// removed before the walking trials) locate joint centres but are no sensors to track
// with: carried into the subject model they would be missing from every trial frame.
#pragma once

#include <string>
#include <vector>

#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// `model` without the sensors among `landmark_sensors` that have no valid sample in at
// least one of `exercises` (a static-only marker); one note per sensor removed.
Model WithoutStaticOnlyLandmarks(const Model& model, const std::vector<Measurements>& exercises,
                                 const std::vector<std::string>& landmark_sensors, std::vector<std::string>* notes);

}  // namespace kinefit
