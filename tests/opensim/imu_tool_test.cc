// OpenSense's IMU placer and IMU IK on kinefit's solver (opensim/imu_tool.h), on the
// OpenSense Rajagopal model: virtual IMUs from a known motion give that motion back,
// placements are recovered whatever way the subject faced, the tracked result does not
// depend on that heading, and the tutorial's real walk gives a plausible knee curve.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/imu_tool.h"
#include "kinefit/math/units.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

const std::string kDir = "imu/opensense";
const std::vector<std::string> kImus = {"pelvis_imu", "torso_imu", "femur_r_imu", "femur_l_imu",
                                        "tibia_r_imu", "tibia_l_imu", "calcn_r_imu", "calcn_l_imu"};

Mat3 Yaw(double angle_rad, const Vec3& up) { return Eigen::AngleAxisd(angle_rad, up).toRotationMatrix(); }

// Arbitrary, distinct IMU mountings; the pelvis IMU's z axis along the pelvis's X axis
// (forward), so that it can be the base IMU with heading axis z.
std::vector<ImuPlacement> KnownPlacements() {
  std::vector<ImuPlacement> p;
  for (std::size_t k = 0; k < kImus.size(); ++k) {
    const double a = 0.3 + 0.7 * static_cast<double>(k);
    p.push_back({kImus[k], MatrixFromBryant123(Vec3(a, -0.5 * a, 0.2 + 0.1 * a))});
  }
  p[0].R_body_imu = AxisRotation(1, std::numbers::pi / 2.0) * AxisRotation(2, 0.4);  // imu z = body x
  return p;
}

OsimModel PlacedModel(const std::vector<ImuPlacement>& placements) {
  const auto file = SharedData(kDir + "/Rajagopal2015_opensense.osim");
  return ParseOsim(PlaceImuFrames(ReadFile(file), file.string(), placements), "placed.osim");
}

// The IMUs' orientations (IMU world = ground turned by R_ground_imuworldᵀ) for the model
// in `states`, as an OpenSense file holds them.
io::OrientationTable VirtualImus(const OsimModel& om, const std::vector<State>& states, const Mat3& R_ground_imuworld,
                                 double rate_hz = 100.0) {
  ModelSpec spec = om.spec;
  spec.sensors.clear();
  for (const std::string& imu : kImus) {
    const OsimFrame* f = om.FindFrame(imu);
    spec.sensors.push_back({imu, "orientation", f->body, f->X_body_frame, {}});
  }
  const Model model = BuildModel(spec);
  KinematicsData kd(model);
  io::OrientationTable t;
  t.rate_hz = rate_hz;
  t.labels = kImus;
  for (std::size_t f = 0; f < states.size(); ++f) {
    t.time_s.push_back(static_cast<double>(f) / rate_hz);
    CalcForwardKinematics(model, states[f], kd);
    for (std::size_t s = 0; s < kImus.size(); ++s) {
      t.q.emplace_back(R_ground_imuworld.transpose() * SensorPose(model, kd, static_cast<int>(s)).R);
    }
  }
  return t;
}

// A walking-like motion of the coordinates the IMUs observe, in OpenSim's CoordinateSet
// order (SI), within each coordinate's range; the others at their defaults.
Eigen::MatrixXd TrueMotion(const OsimModel& om, const Model& model, int frames) {
  Eigen::MatrixXd q(frames, static_cast<Eigen::Index>(om.coordinates.size()));
  for (std::size_t c = 0; c < om.coordinates.size(); ++c) {
    const Coordinate& mc = model.coordinates()[static_cast<std::size_t>(model.FindCoordinate(om.coordinates[c].name))];
    for (int f = 0; f < frames; ++f) {
      double v = mc.default_value;
      if (!mc.locked && mc.coupler < 0 && mc.unit == CoordinateUnit::kRadian) {
        const double lo = std::max(mc.range_min, -1.0), hi = std::min(mc.range_max, 1.0);
        const double phase = 0.37 * static_cast<double>(c) + 2.0 * std::numbers::pi * f / frames;
        v = 0.5 * (lo + hi) + 0.4 * (hi - lo) * std::sin(phase);
      }
      q(f, static_cast<Eigen::Index>(c)) = v;
    }
  }
  return q;
}

std::vector<State> StatesFromMotion(const OsimModel& om, const Model& model, const Eigen::MatrixXd& q) {
  std::vector<State> states;
  for (Eigen::Index f = 0; f < q.rows(); ++f) {
    State s = State::Reference(model);
    for (std::size_t c = 0; c < om.coordinates.size(); ++c) {
      const Coordinate& mc = model.coordinates()[static_cast<std::size_t>(model.FindCoordinate(om.coordinates[c].name))];
      if (mc.q_index >= 0) s.q[mc.q_index] = q(f, static_cast<Eigen::Index>(c));
    }
    EnforceCouplers(model, s);
    states.push_back(s);
  }
  return states;
}

double MaxAbsDeg(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff() / kRadPerDeg; }

// The same, with angles a whole turn apart taken as equal (one posture).
double MaxAngleDifferenceDeg(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).unaryExpr([](double d) { return std::abs(std::remainder(d, 2 * std::numbers::pi)); }).maxCoeff() / kRadPerDeg;
}

TEST(ImuTool, SensorToOpenSimRotationIsSpaceFixedXyz) {
  const Vec3 xyz(0.3, -0.7, 1.1);
  const Mat3 expected = (Eigen::AngleAxisd(xyz.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(xyz.y(), Vec3::UnitY()) *
                         Eigen::AngleAxisd(xyz.x(), Vec3::UnitX())).toRotationMatrix();
  EXPECT_LT((SensorToOpenSimRotation(xyz) - expected).norm(), 1e-15);
  // The tutorial's −π/2 about x: the IMUs' z-up world becomes OpenSim's y-up ground.
  EXPECT_LT((SensorToOpenSimRotation(Vec3(-std::numbers::pi / 2, 0, 0)) * Vec3::UnitZ() - Vec3::UnitY()).norm(), 1e-15);
}

TEST(ImuTool, SetupToolNameDispatchesTheTutorialsSetups) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  EXPECT_EQ(SetupToolName(SharedData(kDir + "/imuInverseKinematics_Setup.xml")), "IMUInverseKinematicsTool");
  EXPECT_EQ(SetupToolName(SharedData(kDir + "/imuPlacer_Setup.xml")), "IMUPlacer");
  EXPECT_THROW(SetupToolName(SharedData(kDir + "/no_such_setup.xml")), InputError);
}

// A motion written as OpenSim's .mot, read back, turned into virtual IMU data on the
// placed model: IMU IK gives the motion back within 1e-6°, and holds exactly what it
// cannot observe.
TEST(ImuTool, VirtualImusFromAMotGiveItsCoordinatesBack) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const OsimModel placed = PlacedModel(KnownPlacements());
  const Mat3 R_ground_imuworld = SensorToOpenSimRotation(Vec3(-std::numbers::pi / 2, 0, 0));
  // The problem's model (unobserved coordinates locked) defines what the motion moves.
  const ImuIkProblem shape =
      BuildImuIkProblem(placed, VirtualImus(placed, {State::Reference(BuildModel(placed.spec))}, R_ground_imuworld), R_ground_imuworld,
                        {}, -INFINITY, INFINITY, "virtual");
  const int frames = 40;
  // Through the states, so that coupled coordinates (the patellae) follow their couplers.
  const Eigen::MatrixXd truth =
      OsimCoordinateValues(placed, shape.model, StatesFromMotion(placed, shape.model, TrueMotion(placed, shape.model, frames)));
  std::vector<double> time(frames);
  for (int f = 0; f < frames; ++f) time[static_cast<std::size_t>(f)] = f / 100.0;
  const auto mot = std::filesystem::temp_directory_path() / "kinefit_imu_truth.mot";
  io::WriteSto(mot, IkMotionTable(time, placed.coordinates, truth));
  const Eigen::MatrixXd from_file = MotionToSi(io::ReadSto(mot), placed.coordinates, mot.string());

  const ImuIkProblem p = BuildImuIkProblem(placed, VirtualImus(placed, StatesFromMotion(placed, shape.model, from_file), R_ground_imuworld),
                                           R_ground_imuworld, {}, -INFINITY, INFINITY, "virtual");
  const auto locked = [&](const char* c) { return p.model.coordinates()[static_cast<std::size_t>(p.model.FindCoordinate(c))].locked; };
  for (const char* c : {"pelvis_tx", "pelvis_ty", "pelvis_tz"}) {
    EXPECT_NE(std::find(p.held.begin(), p.held.end(), c), p.held.end()) << c << " is not observed by the IMUs";
    EXPECT_TRUE(locked(c)) << c;
  }
  for (const char* c : {"arm_flex_r", "mtp_angle_l", "lumbar_bending"}) EXPECT_TRUE(locked(c)) << c << ": locked in the file";
  for (const char* c : {"pelvis_rotation", "hip_rotation_l", "knee_angle_r", "ankle_angle_l"}) {
    EXPECT_EQ(std::find(p.held.begin(), p.held.end(), c), p.held.end()) << c << " is observed";
    EXPECT_FALSE(locked(c)) << c;
  }
  const ImuIkResult r = SolveImuIk(p);
  EXPECT_EQ(r.not_converged, 0);
  const Eigen::MatrixXd got = OsimCoordinateValues(p.osim, p.model, r.states);
  for (std::size_t c = 0; c < p.osim.coordinates.size(); ++c) {
    Eigen::Index f = 0;
    const double e = (got.col(static_cast<Eigen::Index>(c)) - from_file.col(static_cast<Eigen::Index>(c))).cwiseAbs().maxCoeff(&f) / kRadPerDeg;
    EXPECT_LT(e, 1e-6) << p.osim.coordinates[c].name << " frame " << f;
  }
  EXPECT_LT(r.orientation_error_rad.maxCoeff(), 1e-8);
  std::filesystem::remove(mot);
}

ImuPlacerSetup PelvisBaseSetup() {
  ImuPlacerSetup s;
  s.file = "placer.xml";
  s.sensor_to_opensim_rotations = Vec3(-std::numbers::pi / 2, 0, 0);
  s.base_imu_label = "pelvis_imu";
  s.base_heading_axis = "z";
  return s;
}

// A calibration trial in the default pose, the subject facing any way in the lab: the
// placer finds the mountings back and the heading that undoes the lab's.
TEST(ImuTool, PlacerRecoversTheMountingsWhicheverWayTheSubjectFaced) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const auto file = SharedData(kDir + "/Rajagopal2015_opensense.osim");
  const std::string text = ReadFile(file);
  const OsimModel bare = ParseOsim(text, file.string());
  const std::vector<ImuPlacement> known = KnownPlacements();
  const OsimModel placed = PlacedModel(known);
  const ImuPlacerSetup setup = PelvisBaseSetup();
  const Mat3 R_ground_imuworld = SensorToOpenSimRotation(setup.sensor_to_opensim_rotations);
  const Model model = BuildModel(placed.spec);
  for (double facing_deg : {0.0, 137.0, -90.0, 180.0}) {
    State s = State::Reference(model);
    Pose root = RootPose(model, s);
    root.R = Yaw(facing_deg * kRadPerDeg, placed.up) * root.R;
    SetRootPose(model, root, s);
    const ImuPlacerResult r = PlaceImus(setup, bare, text, VirtualImus(placed, {s}, R_ground_imuworld));
    ASSERT_EQ(r.placements.size(), known.size());
    const double turned = std::remainder(r.heading_correction_rad + facing_deg * kRadPerDeg, 2 * std::numbers::pi);
    EXPECT_NEAR(turned, 0.0, 1e-9) << "facing " << facing_deg << "°";
    for (std::size_t k = 0; k < known.size(); ++k) {
      EXPECT_LT(LogSO3(known[k].R_body_imu.transpose() * r.placements[k].R_body_imu).norm(), 1e-9) << known[k].imu;
    }
    // The written model carries the frames, as the reader reads them back.
    const OsimModel again = ParseOsim(r.placed_osim, "again.osim");
    const OsimFrame* f = again.FindFrame("femur_l_imu");
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->body, "femur_l");
    EXPECT_LT((f->X_body_frame.R - known[3].R_body_imu).norm(), 1e-9);
  }
}

TEST(ImuTool, PlacerRefusesAnIncompleteHeadingSetup) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const auto file = SharedData(kDir + "/Rajagopal2015_opensense.osim");
  const std::string text = ReadFile(file);
  const OsimModel bare = ParseOsim(text, file.string());
  const io::OrientationTable cal = io::ReadOpenSenseQuaternions(SharedData(kDir + "/placement_orientations.sto"));
  ImuPlacerSetup s = PelvisBaseSetup();
  s.base_heading_axis = "";
  EXPECT_THROW(PlaceImus(s, bare, text, cal), InputError);
  s = PelvisBaseSetup();
  s.base_imu_label = "head_imu";
  try {
    PlaceImus(s, bare, text, cal);
    ADD_FAILURE() << "a base IMU the file lacks must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head_imu"), std::string::npos) << e.what();
  }
}

TEST(ImuTool, IkOnAModelWithoutImuFramesSaysToPlaceThemFirst) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const OsimModel bare = ReadOsim(SharedData(kDir + "/Rajagopal2015_opensense.osim").string());
  const io::OrientationTable cal = io::ReadOpenSenseQuaternions(SharedData(kDir + "/placement_orientations.sto"));
  try {
    BuildImuIkProblem(bare, cal, Mat3::Identity(), {}, -INFINITY, INFINITY, "placement_orientations.sto");
    ADD_FAILURE() << "a model without IMU frames must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("imu-place"), std::string::npos) << e.what();
  }
}

// The tutorial's walk, tracked with the IMUs placed from its calibration trial.
struct TutorialRun {
  ImuIkProblem problem;
  ImuIkResult result;
};
TutorialRun TrackTutorialWalk(const io::OrientationTable& calibration, const ImuPlacerSetup& placer, double t0, double t1) {
  const auto file = SharedData(kDir + "/Rajagopal2015_opensense.osim");
  const std::string text = ReadFile(file);
  const ImuPlacerResult placed = PlaceImus(placer, ParseOsim(text, file.string()), text, calibration);
  const ImuIkSetup ik = ReadImuIkSetup(SharedData(kDir + "/imuInverseKinematics_Setup.xml").string());
  TutorialRun run;
  run.problem = BuildImuIkProblem(ParseOsim(placed.placed_osim, "placed.osim"),
                                  io::ReadOpenSenseQuaternions(SharedData(kDir + "/walking_orientations.sto")),
                                  SensorToOpenSimRotation(ik.sensor_to_opensim_rotations), ik.orientation_weights, t0, t1, "walk");
  run.result = SolveImuIk(run.problem);
  return run;
}

// The same calibration trial with the subject facing the other way in the lab (every
// IMU turned half a turn about the lab's vertical, z in the IMUs' world): the tracked
// coordinates agree within 2° (OpenSense is held to 10°). Without the heading
// correction they do not, so the test can fail.
TEST(ImuTool, TrackedCoordinatesDoNotDependOnTheCalibrationHeading) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const ImuPlacerSetup placer = ReadImuPlacerSetup(SharedData(kDir + "/imuPlacer_Setup.xml").string());
  const io::OrientationTable cal = io::ReadOpenSenseQuaternions(SharedData(kDir + "/placement_orientations.sto"));
  io::OrientationTable opposite = cal;
  for (Eigen::Quaterniond& q : opposite.q) q = Eigen::Quaterniond(Yaw(std::numbers::pi, Vec3::UnitZ())) * q;
  const auto compare = [&](const ImuPlacerSetup& s) {
    const TutorialRun a = TrackTutorialWalk(cal, s, 10.5, 11.5), b = TrackTutorialWalk(opposite, s, 10.5, 11.5);
    return MaxAngleDifferenceDeg(OsimCoordinateValues(a.problem.osim, a.problem.model, a.result.states),
                     OsimCoordinateValues(b.problem.osim, b.problem.model, b.result.states));
  };
  EXPECT_LT(compare(placer), 2.0);
  ImuPlacerSetup uncorrected = placer;
  uncorrected.base_imu_label.clear();
  uncorrected.base_heading_axis.clear();
  EXPECT_GT(compare(uncorrected), 10.0);
}

// Local maxima above `above` that are the largest within ±`half_window` frames.
std::vector<double> Peaks(const Eigen::VectorXd& x, double above, int half_window) {
  std::vector<double> peaks;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const Eigen::Index lo = std::max<Eigen::Index>(0, i - half_window), hi = std::min<Eigen::Index>(x.size() - 1, i + half_window);
    if (x[i] > above && x[i] >= x.segment(lo, hi - lo + 1).maxCoeff()) peaks.push_back(x[i]);
  }
  return peaks;
}

// The tutorial's setups on its real walk (10.5–17 s): every frame converges, and both
// knees flex once per stride with swing peaks of 55–75°.
TEST(ImuTool, TutorialWalkGivesAPlausibleKneeCurve) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const ImuPlacerSetup placer = ReadImuPlacerSetup(SharedData(kDir + "/imuPlacer_Setup.xml").string());
  const TutorialRun run =
      TrackTutorialWalk(io::ReadOpenSenseQuaternions(SharedData(kDir + "/placement_orientations.sto")), placer, 10.5, 17.0);
  EXPECT_EQ(run.problem.data.num_frames(), 651u);
  EXPECT_EQ(run.result.not_converged, 0);
  const Eigen::MatrixXd q = OsimCoordinateValues(run.problem.osim, run.problem.model, run.result.states) / kRadPerDeg;
  for (const char* knee : {"knee_angle_r", "knee_angle_l"}) {
    const auto c = std::find_if(run.problem.osim.coordinates.begin(), run.problem.osim.coordinates.end(),
                                [&](const OsimCoordinate& x) { return x.name == knee; }) - run.problem.osim.coordinates.begin();
    const Eigen::VectorXd k = q.col(c);
    EXPECT_GE(k.maxCoeff(), 55.0) << knee;
    EXPECT_LE(k.maxCoeff(), 75.0) << knee;
    EXPECT_LT(k.minCoeff(), 15.0) << knee << ": the knee extends in stance";
    const std::vector<double> swings = Peaks(k, 40.0, 40);  // strides ≈ 1.1 s
    EXPECT_GE(swings.size(), 4u) << knee;
    EXPECT_LE(swings.size(), 7u) << knee;
    for (double p : swings) {
      EXPECT_GE(p, 45.0) << knee;
      EXPECT_LE(p, 75.0) << knee;
    }
  }
}

// The files OpenSim's IMU IK writes: the .mot (degrees, every coordinate) and the
// per-IMU orientation errors.
TEST(ImuTool, WritesTheMotionAndTheOrientationErrors) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir));
  const OsimModel placed = PlacedModel(KnownPlacements());
  const Mat3 R = SensorToOpenSimRotation(Vec3(-std::numbers::pi / 2, 0, 0));
  const Model model = BuildModel(placed.spec);
  State s = State::Reference(model);
  s.q[model.coordinates()[static_cast<std::size_t>(model.FindCoordinate("knee_angle_r"))].q_index] = 0.5;
  EnforceCouplers(model, s);
  const ImuIkProblem p = BuildImuIkProblem(placed, VirtualImus(placed, {s, s, s}, R), R, {{"torso_imu", 0.0, 1}}, -INFINITY, INFINITY, "v");
  EXPECT_EQ(p.data.num_sensors(), kImus.size() - 1);  // weight 0: dropped
  const ImuIkResult r = SolveImuIk(p);
  const auto dir = std::filesystem::temp_directory_path() / "kinefit_imu_outputs";
  std::filesystem::remove_all(dir);
  const auto written = WriteImuIkOutputs(p, r, {"walk", "walk.mot", true}, dir);
  ASSERT_EQ(written.size(), 3u);
  const io::NumericTable mot = io::ReadSto(dir / "walk.mot");
  EXPECT_TRUE(mot.in_degrees);
  EXPECT_EQ(mot.labels.size(), placed.coordinates.size());
  EXPECT_NEAR(mot.values(2, mot.Column("knee_angle_r")), 0.5 / kRadPerDeg, 1e-6);
  const io::NumericTable err = io::ReadSto(dir / "walk_orientationErrors.sto");
  EXPECT_EQ(err.labels, p.data.sensor_names);
  EXPECT_LT(err.values.cwiseAbs().maxCoeff(), 1e-8);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace kinefit::opensim
