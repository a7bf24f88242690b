// End to end against OpenSim itself: the gait2354 subject read by kinefit, posed at the
// coordinates of OpenSim's own IK result (subject01_walk1_ik.mot), puts its markers where
// OpenSim put them — at OpenSim's reported distances from the measured ones (MANIFEST:
// per-frame marker RMS 19.8–25.7 mm, mean 21.9 mm). A wrong frame, rotation order,
// spline, scale factor, unit or column order moves the markers by centimetres.
//
// The forward kinematics here is a test oracle written from docs/opensim.md (custom,
// revolute and weld joints, which this model uses); it stands in until the general-joint
// core (issue 11) builds on this branch, and should then be replaced by it.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;
using Values = std::map<std::string, double>;

double AxisValue(const TransformAxisSpec& a, const Values& q) {
  std::vector<double> args;
  for (const auto& c : a.coordinates) args.push_back(q.at(c));
  if (a.function) return a.function->Evaluate(args.data(), nullptr);
  return args.size() == 1 ? args[0] : 0.0;  // identity of its coordinate; none: 0
}

// X_jointP_jointC(q): rotations about the axes in order (body-fixed), then translations
// along the axes of the parent joint frame.
Pose JointTransform(const JointSpec& j, const Values& q) {
  Pose X;
  if (j.type == "custom") {
    for (int i = 0; i < 3; ++i) {
      X.R = X.R * Eigen::AngleAxisd(AxisValue(j.transform[i], q), j.transform[i].axis).toRotationMatrix();
    }
    for (int i = 3; i < 6; ++i) X.p += AxisValue(j.transform[i], q) * j.transform[i].axis;
  } else if (j.type == "revolute") {
    X.R = Eigen::AngleAxisd(q.at(j.coordinates[0].name), j.axes[0]).toRotationMatrix();
  } else if (j.type != "weld") {
    ADD_FAILURE() << "the oracle has no " << j.type << " joint";
  }
  return X;
}

std::map<std::string, Pose> BodyPoses(const ModelSpec& spec, const Values& q) {
  std::map<std::string, Pose> X_world;
  X_world["ground"] = Pose::Identity();
  for (std::size_t placed = 0; placed < spec.joints.size();) {
    const std::size_t before = placed;
    for (const auto& j : spec.joints) {
      if (X_world.count(j.child) || !X_world.count(j.parent)) continue;
      X_world[j.child] = X_world[j.parent] * j.X_parent_jointP * JointTransform(j, q) * j.X_child_jointC.Inverse();
      ++placed;
    }
    if (placed == before) {
      ADD_FAILURE() << "joints do not form a tree from ground";
      break;
    }
  }
  return X_world;
}

TEST(OsimKinematics, Gait2354MarkersAtOpenSimsSolutionAreAtOpenSimsDistances) {
  const auto dir = SharedData("gait/opensim-gait2354");
  KINEFIT_REQUIRE_SHARED(dir);
  const OsimModel model = ReadOsim((dir / "subject01_simbody.osim").string());
  const io::NumericTable mot = io::ReadSto(dir / "subject01_walk1_ik.mot");
  const io::MarkerTable trc = io::ReadTrc(dir / "subject01_walk1.trc");
  const IkSetup setup = ReadIkSetup((dir / "subject01_Setup_IK.xml").string());
  ASSERT_TRUE(mot.in_degrees);
  const Eigen::MatrixXd q_si = MotionToSi(mot, model.coordinates, "subject01_walk1_ik.mot");

  // The markers OpenSim's solver uses: weighted tasks on model markers with data.
  std::vector<std::pair<const SensorSpec*, int>> markers;
  for (const auto& task : setup.marker_tasks) {
    if (!task.apply || task.weight <= 0) continue;
    for (const auto& s : model.spec.sensors) {
      if (s.name == task.name && trc.MarkerIndex(s.name) >= 0) markers.emplace_back(&s, trc.MarkerIndex(s.name));
    }
  }
  ASSERT_EQ(markers.size(), 31u);

  double sum_rms = 0;
  for (std::size_t r = 0; r < mot.time_s.size(); ++r) {
    Values q;
    for (std::size_t c = 0; c < model.coordinates.size(); ++c) {
      q[model.coordinates[c].name] = q_si(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    }
    const auto X = BodyPoses(model.spec, q);
    const auto frame = static_cast<Eigen::Index>(std::lround(mot.time_s[r] * trc.data_rate_hz));
    ASSERT_NEAR(trc.time_s[static_cast<std::size_t>(frame)], mot.time_s[r], 1e-3);  // TRC times have 3 decimals
    double sum_sq = 0;
    for (const auto& [sensor, column] : markers) {
      const Vec3 model_point = X.at(sensor->segment) * sensor->X_segment_sensor.p;
      const Vec3 measured = trc.xyz_m.row(frame).segment<3>(3 * column).transpose();
      sum_sq += (model_point - measured).squaredNorm();
    }
    const double rms = std::sqrt(sum_sq / static_cast<double>(markers.size()));
    EXPECT_GT(rms, 0.0195) << "t = " << mot.time_s[r];
    EXPECT_LT(rms, 0.0260) << "t = " << mot.time_s[r];
    sum_rms += rms;
  }
  EXPECT_NEAR(sum_rms / static_cast<double>(mot.time_s.size()), 0.0219, 0.0002);  // kinefit: 21.94 mm
}

// Every marker of `model` in ground at coordinates `q` (couplers applied first).
std::map<std::string, Vec3> MarkersInGround(const OsimModel& model, Values q) {
  for (const auto& c : model.spec.couplers) {
    std::vector<double> args;
    for (const auto& name : c.independent) args.push_back(q.at(name));
    q[c.dependent] = c.function.Evaluate(args.data(), nullptr);
  }
  const auto X = BodyPoses(model.spec, q);
  std::map<std::string, Vec3> out;
  for (const auto& s : model.spec.sensors) out[s.name] = X.at(s.segment) * s.X_segment_sensor.p;
  return out;
}

// Random postures within each coordinate's range (±1 where it has none).
std::vector<Values> Postures(const OsimModel& model, int n) {
  std::vector<Values> out(static_cast<std::size_t>(n));
  unsigned state = 12345;
  auto uniform = [&] { return (state = state * 1664525u + 1013904223u) / 4294967296.0; };
  for (auto& q : out) {
    for (const auto& j : model.spec.joints) {
      for (const auto& c : j.coordinates) {
        const double lo = c.range_min.value_or(-1), hi = c.range_max.value_or(1);
        q[c.name] = lo + (hi - lo) * uniform();
      }
    }
  }
  return out;
}

// MANIFEST: the two versions of a model "must give the same kinematics (same marker
// positions at the same coordinates)".
TEST(OsimKinematics, BothFormatVersionsPutTheMarkersInTheSamePlaces) {
  KINEFIT_REQUIRE_SHARED(SharedData("opensim/models"));
  const OsimModel leg_new = ReadOsim(SharedData("opensim/models/leg6dof9musc.osim").string());
  const OsimModel leg_old = ReadOsim(SharedData("opensim/models/leg6dof9musc_v20303.osim").string());
  const OsimModel arm_new = ReadOsim(SharedData("opensim/models/arm26.osim").string());
  const OsimModel arm_old = ReadOsim(SharedData("opensim/models/arm26_v30000.osim").string());
  for (const Values& q : Postures(leg_new, 20)) {
    const auto a = MarkersInGround(leg_new, q), b = MarkersInGround(leg_old, q);
    ASSERT_EQ(a.size(), 12u);
    for (const auto& [name, p] : a) EXPECT_LT((p - b.at(name)).norm(), 1e-12) << name;
  }
  // arm26.osim stands on a base welded 0.8 m above ground; the old file has none.
  for (const Values& q : Postures(arm_new, 20)) {
    const auto a = MarkersInGround(arm_new, q), b = MarkersInGround(arm_old, q);
    ASSERT_EQ(b.size(), 2u);
    for (const auto& [name, p] : b) EXPECT_LT((a.at(name) - Vec3(0, 0.8, 0) - p).norm(), 1e-12) << name;
  }
}

}  // namespace
}  // namespace kinefit::opensim
