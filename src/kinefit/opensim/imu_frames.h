// The model file OpenSense's IMUPlacer writes: the input .osim with one PhysicalOffsetFrame
// per IMU. As IMUPlacer::run does it: IMU "<body>_imu" belongs to body "<body>"; a frame
// of that name that exists already keeps its translation and takes the new rotation;
// otherwise one is added to the body's <components>, at the body's mass centre. Everything
// else in the file is kept (muscles, geometry, comments).
#pragma once

#include <string>
#include <vector>

#include "kinefit/math/types.h"

namespace kinefit::opensim {

struct ImuPlacement {
  std::string imu;  // e.g. "pelvis_imu"
  Mat3 R_body_imu;  // the IMU's axes in its body frame
};

// Returns the text of the placed model. Throws InputError naming `name_for_errors` for
// malformed XML, an IMU name without the _imu suffix, or a body the model lacks.
std::string PlaceImuFrames(const std::string& osim_text, const std::string& name_for_errors,
                           const std::vector<ImuPlacement>& placements);

}  // namespace kinefit::opensim
