// Measurements in a model's sensor order: the one place that decides which data column
// serves which model sensor (tracking and calibration both start here).
#pragma once

#include <string>
#include <vector>

#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// `data` re-ordered to the model's sensors, matched by name: model sensor s gets the data
// column of its name, and a model sensor without one is missing (quality 0) in every
// frame. A data sensor serves a model sensor of its own kind, and a combined one also a
// position or an orientation sensor (it measures both). Data columns the model lacks go to
// `unknown` (the caller decides whether that is an error). Throws InputError, prefixed by
// `source` (an exercise's name; may be empty), for a column of a kind that cannot serve its
// model sensor. Times are kept; events are not (they belong to the recording).
Measurements MapSensors(const Model& model, const Measurements& data, std::vector<std::string>* unknown,
                        const std::string& source = "");

}  // namespace kinefit
