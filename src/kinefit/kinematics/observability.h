// Is every segment's pose determined by the sensors (thesis 5.3)? kinefit answers with
// the rank of the sensor Jacobian at a generic posture rather than with counting rules,
// so that any mix of position, orientation and combined sensors, and locks, is judged
// by one test: a direction of motion that moves no sensor (a null vector) is a DOF the
// data cannot fix. Each such DOF is reported with the joint axis whose lock would fix it.
// The test runs on the tree (6-column blocks per segment, observability.cc), linear in the
// model size; the dense rank test it replaces stays as the reference the tests compare with.
#pragma once

#include <string>
#include <vector>

#include "kinefit/model/model.h"

namespace kinefit {

struct UnobservedDof {
  int segment = -1;        // the segment that can move freely
  int joint = -1;          // the joint whose rotation is free; -1 for the root
  int axis = -1;           // 0..2: the parent-joint-frame axis closest to the free rotation;
                           // for the root, 0..2 translation, 3..5 rotation
  std::string message;     // "LLowerLeg: rotation about axis 3 of LKnee is not observed; ..."
};

struct ObservabilityReport {
  int num_dof = 0;
  int rank = 0;
  std::vector<bool> segment_observable;  // per segment
  std::vector<UnobservedDof> unobserved;
  bool AllObservable() const { return unobserved.empty(); }
};

// `sensor_present`: per sensor, whether it contributes (empty: all). Locks active at
// `time_s` count as constraints (hard or soft alike).
ObservabilityReport CheckObservability(const Model& model, const std::vector<bool>& sensor_present = {},
                                       double time_s = 0.0);

// The same answer from one SVD of the whole sensor Jacobian: O(n³), the reference that the
// tree form is tested against; not for production use.
ObservabilityReport CheckObservabilityDense(const Model& model, const std::vector<bool>& sensor_present = {},
                                            double time_s = 0.0);

}  // namespace kinefit
