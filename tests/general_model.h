// A test model with one joint of each type, a knee-like custom joint whose translations
// are splines of its angle, a patella-like branch coupled to that angle and a locked
// coordinate, three markers per segment; and random postures of it.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <random>
#include <string>

#include "kinefit/kinematics/state.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"

namespace kinefit::testing {

// A chain through one joint of each type, a knee-like custom joint whose translations are
// splines of its angle, a patella-like branch coupled to that angle, and a locked coordinate.
constexpr const char* kAllJoints = R"(kinefit_model: 1
name: all-joints
segments:
  - {name: base}
  - {name: s1}
  - {name: s2}
  - {name: s3}
  - {name: s4}
  - {name: s5}
  - {name: s6}
  - {name: s7}
  - {name: s8}
  - {name: pat}
joints:
  - {name: pin, type: revolute, parent: base, child: s1, parent_frame: {position: [0.1, 0, 0]}, axes: [[0, 1, 0]],
     coordinates: [{name: pin_angle, range_deg: [-170, 170]}]}
  - {name: slide, type: prismatic, parent: s1, child: s2, parent_frame: {position: [0, 0.2, 0], bryant_deg: [10, 0, 20]},
     child_frame: {position: [0.01, 0, 0.02]}, axes: [[1, 1, 0]]}
  - {name: uni, type: universal, parent: s2, child: s3, parent_frame: {position: [0, 0, 0.3]}}
  - {name: gim, type: gimbal, parent: s3, child: s4, parent_frame: {position: [0.2, 0, 0]}, axes: [[0, 0, 1], [1, 0, 0], [0, 1, 0]]}
  - {name: pla, type: planar, parent: s4, child: s5, parent_frame: {position: [0, 0.1, 0.1], bryant_deg: [0, 30, 0]}}
  - name: knee
    type: custom
    parent: s5
    child: s6
    parent_frame: {position: [0, 0, -0.4]}
    coordinates: [{name: knee_angle, range_deg: [-120, 10]}]
    transform:
      - {axis: [1, 0, 0], coordinates: [knee_angle]}
      - {axis: [0, 1, 0]}
      - {axis: [0, 0, 1], coordinates: [knee_angle], function: {type: polynomial, coefficients: [0.1, 0.0]}}
      - {axis: [0, 1, 0], coordinates: [knee_angle], function: {type: natural_cubic_spline, x: [-2.09, -1.2, -0.5, 0, 0.17], y: [-0.003, 0.004, 0.004, -0.001, -0.003]}}
      - {axis: [0, 0, 1], coordinates: [knee_angle], function: {type: natural_cubic_spline, x: [-2.09, -1.2, -0.5, 0, 0.17], y: [-0.42, -0.41, -0.40, -0.396, -0.395]}}
      - {axis: [1, 0, 0]}
  - {name: weld, type: weld, parent: s6, child: s7, parent_frame: {position: [0, 0.05, -0.1], bryant_deg: [5, 5, 5]}}
  - {name: ball, type: ball, parent: s7, child: s8, parent_frame: {position: [0, 0, -0.2]}}
  - name: patfem
    type: custom
    parent: s5
    child: pat
    parent_frame: {position: [0, 0.05, -0.38]}
    coordinates: [{name: pat_angle}, {name: pat_lock, default_deg: 7, locked: true}]
    transform:
      - {axis: [1, 0, 0], coordinates: [pat_angle]}
      - {axis: [0, 0, 1], coordinates: [pat_lock]}
      - {axis: [0, 1, 0]}
      - {axis: [0, 1, 0], coordinates: [pat_angle], function: {type: multiplier, scale: 0.02, function: {type: linear, coefficients: [1, 0.5]}}}
      - {axis: [0, 0, 1]}
      - {axis: [1, 0, 0]}
couplers:
  - {name: pat_follows_knee, dependent: pat_angle, independent: [knee_angle], function: {type: piecewise_linear, x: [-2.1, -1, 0, 0.2], y: [-1.0, -0.6, 0.1, 0.15]}}
)";

inline std::string WithMarkers(const std::string& model) {
  std::string out = model + "sensors:\n";
  const char* segs[] = {"base", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "pat"};
  int i = 0;
  for (const char* s : segs) {
    for (int k = 0; k < 3; ++k, ++i) {
      const double a = 0.05 + 0.01 * (i % 5), b = -0.04 + 0.013 * (i % 7), c = 0.03 * (k - 1);
      out += "  - {name: " + std::string(s) + "_m" + std::to_string(k) + ", type: position, segment: " + s +
             ", position: [" + std::to_string(k == 0 ? a : 0.01) + ", " + std::to_string(k == 1 ? b : 0.02) + ", " +
             std::to_string(k == 2 ? 0.06 : c) + "]}\n";
    }
  }
  return out;
}

inline Model AllJoints() { return BuildModel(ParseModelYaml(WithMarkers(kAllJoints), "all-joints.yaml")); }

inline State RandomState(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  State s = State::Reference(m);
  for (const Coordinate& c : m.coordinates()) {
    if (c.derived || c.locked || c.coupler >= 0) continue;
    s.q[c.q_index] = std::clamp(c.default_value + (c.unit == CoordinateUnit::kMetre ? 0.1 : 1.0) * u(rng), c.range_min, c.range_max);
  }
  for (Mat3& R : s.R_jointP_jointC) R = ExpSO3(Vec3(u(rng), u(rng), u(rng)));
  SetRootPose(m, {ExpSO3(Vec3(u(rng), u(rng), u(rng))), Vec3(u(rng), u(rng), 1.0)}, s);
  EnforceCouplers(m, s);
  return s;
}

// A chain of `n` segments joined by ball joints (1.5 m long whatever n), two markers on
// each segment and three on the first: observable, 6 + 3 (n - 1) DOF.
inline Model ChainModel(int n) {
  std::string yaml = "kinefit_model: 1\nname: chain\nsegments:\n";
  for (int k = 0; k < n; ++k) yaml += fmt::format("  - {{name: s{}, length: {}}}\n", k, 1.5 / n);
  yaml += "joints:\n";
  for (int k = 1; k < n; ++k) {
    yaml += fmt::format("  - {{name: j{0}, type: ball, parent: s{1}, child: s{0}, parent_frame: {{position: [0, 0, {2}]}}}}\n", k, k - 1, -1.5 / n);
  }
  yaml += "sensors:\n  - {name: base, type: position, segment: s0, position: [0.03, 0.01, 0]}\n";
  for (int k = 0; k < n; ++k) {
    yaml += fmt::format("  - {{name: a{0}, type: position, segment: s{0}, position: [0.02, 0, {1}]}}\n", k, -0.5 * 1.5 / n);
    yaml += fmt::format("  - {{name: b{0}, type: position, segment: s{0}, position: [0, 0.02, {1}]}}\n", k, -0.7 * 1.5 / n);
  }
  return BuildModel(ParseModelYaml(yaml, "chain.yaml"));
}

// A binary tree of `n` segments (segment k hangs from segment (k − 1) / 2, left or right)
// joined by ball joints, 0.1 m each, two markers per segment and three on the first:
// observable, 6 + 3 (n − 1) DOF, depth log2(n) where a chain's is n.
inline Model BinaryTreeModel(int n) {
  std::string yaml = "kinefit_model: 1\nname: binary-tree\nsegments:\n";
  for (int k = 0; k < n; ++k) yaml += fmt::format("  - {{name: s{}, length: 0.1}}\n", k);
  yaml += "joints:\n";
  for (int k = 1; k < n; ++k) {
    yaml += fmt::format("  - {{name: j{0}, type: ball, parent: s{1}, child: s{0}, parent_frame: {{position: [{2}, 0, -0.1]}}}}\n", k,
                        (k - 1) / 2, k % 2 == 1 ? 0.03 : -0.03);
  }
  yaml += "sensors:\n  - {name: base, type: position, segment: s0, position: [0.03, 0.01, 0]}\n";
  for (int k = 0; k < n; ++k) {
    yaml += fmt::format("  - {{name: a{0}, type: position, segment: s{0}, position: [0.02, 0, -0.05]}}\n", k);
    yaml += fmt::format("  - {{name: b{0}, type: position, segment: s{0}, position: [0, 0.02, -0.07]}}\n", k);
  }
  return BuildModel(ParseModelYaml(yaml, "binary-tree.yaml"));
}

}  // namespace kinefit::testing
