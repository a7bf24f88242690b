// Random tree models for the tree-structured algorithms (observability, the tree LM
// step): every joint type that a tree can hold (ball, revolute, prismatic, universal,
// gimbal, planar, custom with translations that follow a rotation), random branching,
// random sensors of a chosen mix, locks, locked coordinates and couplers.
#pragma once

#include <fmt/format.h>

#include <random>
#include <string>

#include "kinefit/math/so3.h"
#include "kinefit/model/model_spec.h"

namespace kinefit::testing {

enum class SensorMix { kMarkers, kOrientations, kMixed };

struct RandomTreeOptions {
  int segments = 8;
  SensorMix sensors = SensorMix::kMixed;
  int min_sensors_per_segment = 0;  // min..max per segment (the root has at least one more)
  int max_sensors_per_segment = 2;
  bool locks = false;               // soft and hard locks, locked coordinates, clamped ranges
  bool couplers = false;
  bool ball_only = false;           // ball joints only (a free root): the thesis's model
};

inline Model RandomTreeModel(std::mt19937& rng, const RandomTreeOptions& o) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&] { return Vec3(u(rng), u(rng), u(rng)).normalized(); };
  auto pick = [&](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
  ModelSpec spec;
  spec.name = "random-tree";
  std::vector<std::string> revolute_coordinates;  // candidates for couplers
  for (int k = 0; k < o.segments; ++k) {
    SegmentSpec seg;
    seg.name = fmt::format("s{}", k);
    seg.length_m = 0.2;
    spec.segments.push_back(seg);
    if (k == 0) continue;
    JointSpec j;
    j.name = fmt::format("j{}", k);
    j.parent = fmt::format("s{}", k - 1 - pick(std::min(k, 3)));
    j.child = seg.name;
    j.X_parent_jointP = {ExpSO3(0.5 * Vec3(u(rng), u(rng), u(rng))), 0.15 * Vec3(u(rng), u(rng), u(rng)) - Vec3(0, 0, 0.1)};
    j.X_child_jointC = {Mat3::Identity(), 0.03 * Vec3(u(rng), u(rng), u(rng))};
    static const char* kTypes[] = {"ball", "revolute", "prismatic", "universal", "gimbal", "planar", "custom"};
    j.type = o.ball_only ? "ball" : kTypes[pick(7)];
    if (j.type == "revolute" || j.type == "prismatic") j.axes = {unit()};
    if (j.type == "custom") {
      j.coordinates = {CoordinateSpec{.name = j.name + "_a"}, CoordinateSpec{.name = j.name + "_b"}};
      j.transform.resize(6);
      j.transform[0] = {unit(), {j.name + "_a"}, std::nullopt};
      j.transform[1] = {unit(), {j.name + "_b"}, std::nullopt};
      j.transform[2] = {Vec3::UnitZ(), {}, std::nullopt};
      j.transform[3] = {Vec3::UnitX(), {j.name + "_a"}, Function::Linear({0.02}, 0.0)};
      j.transform[4] = {Vec3::UnitY(), {j.name + "_a"}, Function::Polynomial({0.01, -0.005, 0.0})};
      j.transform[5] = {Vec3::UnitZ(), {}, std::nullopt};
    }
    if (j.type == "revolute") {
      j.coordinates = {CoordinateSpec{.name = j.name + "_q"}};
      if (o.locks && pick(6) == 0) {
        j.coordinates[0].locked = true;
        j.coordinates[0].default_value = 0.2;
      } else {
        revolute_coordinates.push_back(j.name + "_q");
        if (o.locks && pick(3) == 0) {
          j.coordinates[0].clamped = true;
          j.coordinates[0].range_min = -0.25;
          j.coordinates[0].range_max = 0.25;
        }
      }
    }
    spec.joints.push_back(j);
    if (o.locks && pick(4) == 0) {
      LockSpec l;
      l.joint = j.name;
      l.axis = 1;
      if (j.type == "ball" || j.type == "gimbal") l.axis = 1 + pick(3);
      if (j.type == "universal") l.axis = 1 + pick(2);
      l.mode = pick(2) == 0 ? "soft" : "hard";
      l.angle_rad = 0.1;
      if (j.type != "revolute" || !j.coordinates[0].locked) spec.locks.push_back(l);
    }
  }
  if (o.couplers && revolute_coordinates.size() >= 2) {
    const std::size_t d = revolute_coordinates.size() - 1;
    spec.couplers.push_back({"c0", revolute_coordinates[d], {revolute_coordinates[0]}, Function::Linear({0.5}, 0.1), {}});
  }
  int id = 0;
  for (int k = 0; k < o.segments; ++k) {
    const int lo = o.min_sensors_per_segment + (k == 0 ? 1 : 0);
    const int count = lo + pick(std::max(o.max_sensors_per_segment - lo, 0) + 1);
    for (int i = 0; i < count; ++i) {
      SensorSpec s;
      s.name = fmt::format("m{}", id++);
      s.segment = fmt::format("s{}", k);
      s.X_segment_sensor = {ExpSO3(Vec3(u(rng), u(rng), u(rng))), 0.08 * Vec3(u(rng), u(rng), u(rng))};
      static const char* kKinds[] = {"position", "orientation", "combined"};
      s.kind = o.sensors == SensorMix::kMarkers ? "position" : o.sensors == SensorMix::kOrientations ? "orientation" : kKinds[pick(3)];
      spec.sensors.push_back(s);
    }
  }
  return BuildModel(spec);
}

}  // namespace kinefit::testing
