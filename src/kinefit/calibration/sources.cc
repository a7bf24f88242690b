// Segment pose sources (real and virtual combined sensors) and the posture from sensors.
#include <array>
#include <cmath>
#include <optional>

#include "kinefit/calibration/calibration.h"
#include "kinefit/calibration/internal.h"
#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/motion/map_sensors.h"

namespace kinefit::calib {

namespace {
// Markers closer to one line than this cannot fix a rotation (FitRigid's test).
constexpr double kCollinearTolerance_m = 1e-4;
}  // namespace

ExerciseSamples MapToModel(const Model& model, const Measurements& m, const std::string& name,
                           std::vector<std::string>* unknown, int* matched) {
  std::vector<std::string> not_in_model;
  Measurements mapped = MapSensors(model, m, &not_in_model, name);
  if (matched) *matched = static_cast<int>(m.num_sensors() - not_in_model.size());
  if (unknown) unknown->insert(unknown->end(), not_in_model.begin(), not_in_model.end());
  ExerciseSamples ex;
  ex.name = name;
  ex.time_s = std::move(mapped.time_s);
  ex.num_sensors = model.sensors().size();
  ex.samples = std::move(mapped.samples);
  return ex;
}

std::string DescribeSource(const Model& model, const PoseSource& source) {
  const auto name = [&](int s) { return model.sensors()[s].name; };
  switch (source.kind) {
    case SourceKind::kNone: return "none";
    case SourceKind::kOrientation: return "orientation sensor " + name(source.sensor) + " (no position)";
    case SourceKind::kSensor: return "combined sensor " + name(source.sensor);
    case SourceKind::kCluster: {
      std::vector<std::string> names;
      for (int s : source.markers) names.push_back(name(s));
      return "virtual combined sensor from markers " + Join(names);
    }
    case SourceKind::kOrientationPlusPosition:
      return "orientation sensor " + name(source.sensor) + " + marker " + name(source.position_sensor);
  }
  return "?";
}

double CalcSourcePose(const PoseSource& source, std::span<const Sample> frame, Pose* X) {
  switch (source.kind) {
    case SourceKind::kNone: return 0.0;
    case SourceKind::kOrientation:
    case SourceKind::kSensor: {
      const Sample& s = frame[source.sensor];
      if (!s.valid()) return 0.0;
      X->R = s.R_world;
      X->p = s.p_world;
      return s.quality;
    }
    case SourceKind::kOrientationPlusPosition: {
      const Sample& r = frame[source.sensor];
      const Sample& p = frame[source.position_sensor];
      if (!r.valid() || !p.valid()) return 0.0;
      X->R = r.R_world;
      X->p = p.p_world;
      return std::min(r.quality, p.quality);
    }
    case SourceKind::kCluster: {
      // Weighted rigid fit of the cluster template to this frame's markers (11.3);
      // missing markers get weight 0, and fewer than 3 leave the segment without a pose.
      std::array<Vec3, 16> local, world;
      std::array<double, 16> w;
      const std::size_t n = std::min<std::size_t>(source.markers.size(), local.size());
      int valid = 0;
      double q_sum = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        const Sample& s = frame[source.markers[k]];
        local[k] = source.p_cluster[k];
        world[k] = s.valid() ? s.p_world : Vec3::Zero();
        w[k] = s.valid() ? s.quality : 0.0;
        if (s.valid()) {
          ++valid;
          q_sum += s.quality;
        }
      }
      if (valid < 3) return 0.0;
      try {
        const RigidFitResult fit = FitRigid(std::span<const Vec3>(local.data(), n), std::span<const Vec3>(world.data(), n),
                                            std::span<const double>(w.data(), n), kCollinearTolerance_m);
        *X = fit.X_world_local;
      } catch (const InputError&) {
        return 0.0;  // the remaining markers are collinear in this frame
      }
      return q_sum / valid;
    }
  }
  return 0.0;
}

Pose AveragePoses(std::span<const Pose> poses) {
  Pose mean;
  if (poses.empty()) return mean;
  Mat3 R_sum = Mat3::Zero();
  Vec3 p_sum = Vec3::Zero();
  for (const Pose& X : poses) {
    R_sum += X.R;
    p_sum += X.p;
  }
  mean.R = Orthonormalize(R_sum);
  mean.p = p_sum / static_cast<double>(poses.size());
  return mean;
}

State EstimatePostureFromSamples(const Model& model, std::span<const Sample> frame) {
  const std::size_t nseg = model.segments().size();
  std::vector<std::optional<Mat3>> R_world_seg(nseg);
  std::vector<std::optional<Vec3>> p_world_seg(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    const std::vector<int>& on = model.SensorsOn(static_cast<int>(g));
    // A combined sensor gives the whole pose by inverting its placement (6.6).
    for (int s : on) {
      const Sensor& sensor = model.sensors()[s];
      if (sensor.kind != SensorKind::kCombined || !frame[s].valid()) continue;
      const Pose X_world_seg = Pose{frame[s].R_world, frame[s].p_world} * sensor.X_segment_sensor.Inverse();
      R_world_seg[g] = X_world_seg.R;
      p_world_seg[g] = X_world_seg.p;
      break;
    }
    if (R_world_seg[g]) continue;
    std::vector<Vec3> local, world;
    for (int s : on) {
      const Sensor& sensor = model.sensors()[s];
      if (sensor.kind != SensorKind::kPosition || !frame[s].valid()) continue;
      local.push_back(sensor.X_segment_sensor.p);
      world.push_back(frame[s].p_world);
    }
    if (local.size() >= 3) {
      try {
        const RigidFitResult fit = FitRigid(local, world, {}, kCollinearTolerance_m);
        R_world_seg[g] = fit.X_world_local.R;
        p_world_seg[g] = fit.X_world_local.p;
        continue;
      } catch (const InputError&) {
        // collinear markers: fall through to an orientation sensor, if any
      }
    }
    for (int s : on) {
      const Sensor& sensor = model.sensors()[s];
      if (sensor.kind != SensorKind::kOrientation || !frame[s].valid()) continue;
      R_world_seg[g] = frame[s].R_world * sensor.X_segment_sensor.R.transpose();
      break;
    }
    if (R_world_seg[g] && !local.empty()) p_world_seg[g] = world[0] - *R_world_seg[g] * local[0];
  }

  State state = State::Reference(model);
  SetRootPose(model, {R_world_seg[0] ? *R_world_seg[0] : Mat3::Identity(), p_world_seg[0] ? *p_world_seg[0] : Vec3::Zero()},
              state);
  // Joint rotations = relative rotations of the joint frames (6.8); a segment without an
  // orientation keeps its parent's (joint rotation identity).
  KinematicsData data(model);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    CalcForwardKinematics(model, state, data);  // parents are final before their children
    if (!R_world_seg[joint.child]) continue;
    const Mat3 R_world_jointP = data.X_world_segment[joint.parent].R * joint.X_parent_jointP.R;
    const Mat3 R_world_jointC = *R_world_seg[joint.child] * joint.X_child_jointC.R;
    state.R_jointP_jointC[j] = Orthonormalize(R_world_jointP.transpose() * R_world_jointC);
  }
  if (!p_world_seg[0]) {
    // No position on the root: shift the whole model so that the first segment with a
    // measured position sits there.
    CalcForwardKinematics(model, state, data);
    for (std::size_t g = 1; g < nseg; ++g) {
      if (!p_world_seg[g]) continue;
      Pose root = RootPose(model, state);
      root.p += *p_world_seg[g] - data.X_world_segment[g].p;
      SetRootPose(model, root, state);
      break;
    }
  }
  return state;
}

}  // namespace kinefit::calib

namespace kinefit {

State EstimatePosture(const Model& model, const Measurements& m, std::size_t frame) {
  if (frame >= m.num_frames()) {
    throw InputError("EstimatePosture: frame " + std::to_string(frame) + " is out of range (the data have " +
                     std::to_string(m.num_frames()) + " frames)");
  }
  Measurements one;
  one.sensor_names = m.sensor_names;
  one.kinds = m.kinds;
  one.time_s = {m.time_s[frame]};
  one.samples.assign(m.samples.begin() + static_cast<std::ptrdiff_t>(frame * m.num_sensors()),
                     m.samples.begin() + static_cast<std::ptrdiff_t>((frame + 1) * m.num_sensors()));
  const calib::ExerciseSamples ex = calib::MapToModel(model, one, "data", nullptr, nullptr);
  return calib::EstimatePostureFromSamples(model, ex.frame(0));
}

}  // namespace kinefit
