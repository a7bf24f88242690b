#include "kinefit/motion/sensor_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/lab_files.h"
#include "run_kinefit.h"
#include "test_util.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;
using testing::ThrowsInputError;

constexpr double kExact_m = 1e-9;

SensorMap Parse(const std::string& sensors, const std::string& head = "") {
  return ParseSensorMap("kinefit_sensor_map: 1\n" + head + "sensors:\n" + sensors, "m.yaml");
}

// One frame of position sensors named `labels`, at the given points.
Measurements Markers(const std::vector<std::string>& labels, const std::vector<Vec3>& p, int frames = 1) {
  Measurements m;
  m.sensor_names = labels;
  m.kinds.assign(labels.size(), SensorKind::kPosition);
  for (int f = 0; f < frames; ++f) {
    m.time_s.push_back(0.01 * f);
    for (const Vec3& x : p) m.samples.push_back(Sample{1.0, x, Mat3::Identity()});
  }
  return m;
}

// --- Parsing -----------------------------------------------------------------------------

TEST(SensorMapFile, ParsesEverySourceAndPlacement) {
  const SensorMap map = Parse(
      "  - {marker: R.ASIS, segment: Pelvis, position: [0.1, 0.05, 0.08]}\n"
      "  - {name: RThighCluster, markers: [a, b, c], segment: RThigh}\n"
      "  - {imu: pelvis_imu, segment: Pelvis, placement: approximate, bryant_deg: [0, 0, 90]}\n"
      "  - {rigid_body: Body1, name: Pelvis6D, segment: Pelvis, optional: true}\n",
      "name: test\nmodel: lower-limb\ndata_frame: {up: +y}\ncluster_reference: {from_s: 0, to_s: 0.5}\n");
  ASSERT_EQ(map.sensors.size(), 4u);
  EXPECT_EQ(map.name, "test");
  EXPECT_EQ(map.model, "lower-limb");
  const SensorMapEntry& asis = map.sensors[0];
  EXPECT_EQ(asis.name, "R.ASIS");  // named by its label
  EXPECT_EQ(asis.kind(), SensorKind::kPosition);
  EXPECT_EQ(asis.placement, Placement::kGiven);  // a position given, no placement: given
  EXPECT_EQ(asis.X_segment_sensor.p, Vec3(0.1, 0.05, 0.08));
  EXPECT_EQ(asis.line, 7);
  EXPECT_EQ(map.sensors[1].kind(), SensorKind::kCombined);
  EXPECT_EQ(map.sensors[1].placement, Placement::kCalibrate);  // nothing given: calibrate
  EXPECT_EQ(map.sensors[1].labels.size(), 3u);
  EXPECT_EQ(map.sensors[2].kind(), SensorKind::kOrientation);
  EXPECT_EQ(map.sensors[2].placement, Placement::kApproximate);
  EXPECT_LT((map.sensors[2].X_segment_sensor.R - AxisRotation(2, M_PI / 2)).norm(), 1e-12);
  EXPECT_TRUE(map.sensors[3].optional);
  EXPECT_EQ(map.sensors[3].source, MapSource::kRigidBody);
  EXPECT_EQ(*map.reference_to_s, 0.5);
  EXPECT_EQ(map.Find("Pelvis6D"), 3);
  EXPECT_EQ(map.Where(6), "m.yaml:6");
}

TEST(SensorMapFile, ErrorsNameTheLineAndWhatWasExpected) {
  const auto error = [](const std::string& sensors, std::initializer_list<std::string_view> fragments) {
    return ThrowsInputError([&] { Parse(sensors); }, fragments);
  };
  EXPECT_TRUE(error("  - {markr: A, segment: Pelvis}\n", {"m.yaml:3:", "unknown key 'markr'", "did you mean marker or markers?"}));
  EXPECT_TRUE(error("  - {marker: A, imu: B, segment: Pelvis}\n", {"m.yaml:3:", "exactly one of marker", "got 2"}));
  EXPECT_TRUE(error("  - {segment: Pelvis}\n", {"exactly one of marker", "got 0"}));
  EXPECT_TRUE(error("  - {name: C, markers: [a, b], segment: Pelvis}\n", {"m.yaml:3:", "at least 3 markers", "got 2"}));
  EXPECT_TRUE(error("  - {name: C, markers: [a, b, a], segment: Pelvis}\n", {"lists a label twice"}));
  EXPECT_TRUE(error("  - {markers: [a, b, c], segment: Pelvis}\n", {"a cluster (markers) needs a name"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis}\n  - {marker: A, segment: LThigh}\n",
                    {"m.yaml:4:", "sensor 'A' is defined twice (first at line 3)"}));
  EXPECT_TRUE(error("  - {marker: A}\n", {"sensor 'A': missing 'segment'"}));
  EXPECT_TRUE(error("  - {marker: Long name, segment: Pelvis}\n", {"without spaces"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, placement: calibrate, position: [0, 0, 0]}\n",
                    {"placement is calibrate, but a pose is given"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, placement: given}\n", {"placement given needs a position"}));
  EXPECT_TRUE(error("  - {rigid_body: B, segment: Pelvis, placement: approximate, position: [0, 0, 0]}\n",
                    {"needs a position and a rotation"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, bryant_deg: [0, 0, 1]}\n", {"a marker is a position sensor; it has no rotation"}));
  EXPECT_TRUE(error("  - {imu: A, segment: Pelvis, position: [0, 0, 0]}\n", {"an IMU is an orientation sensor"}));
  EXPECT_TRUE(error("  - {imu: A, segment: Pelvis, rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}\n",
                    {"m.yaml:3:", "is not a rotation matrix"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, placement: maybe, position: [0, 0, 0]}\n",
                    {"placement must be given, approximate or calibrate, got 'maybe'"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, optional: yes}\n", {"optional must be true or false"}));
  EXPECT_TRUE(error("  - {marker: A, segment: Pelvis, position: [0, 0]}\n", {"list of 3 numbers"}));
  EXPECT_TRUE(ThrowsInputError([] { Parse("  - {marker: A, segment: Pelvis}\n", "data_frame: {up: +y, forward: +y}\n"); },
                               {"m.yaml:2:", "forward must be perpendicular to up"}));
  EXPECT_TRUE(ThrowsInputError([] { Parse("  - {marker: A, segment: Pelvis}\n", "data_frame: {up: w}\n"); },
                               {"must be one of +x, -x"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSensorMap("name: x\n", "m.yaml"); }, {"m.yaml:1:", "not a kinefit sensor map"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSensorMap("kinefit_sensor_map: 1\nsensors: [\n", "m.yaml"); }, {"YAML syntax error"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSensorMap("kinefit_sensor_map: 1\nsensor: []\n", "m.yaml"); },
                               {"m.yaml:2:", "unknown key 'sensor'", "did you mean sensors?"}));
}

TEST(SensorMapFile, UnknownMapNamesTheBuiltins) {
  EXPECT_TRUE(ThrowsInputError([] { LoadSensorMap("gait2345"); },
                               {"'gait2345' is neither a file nor a built-in map", "built-ins:", "did you mean gait2354"}));
}

// The build embeds data/sensor-maps/*.yaml (a folder of its own beside models/, sensors/);
// every built-in parses and names only segments of the lower-limb model.
TEST(SensorMapFile, BuiltinMapsAreEmbeddedAndFitTheLowerLimbModel) {
  const auto names = BuiltinSensorMaps();
  for (const char* expected : {"gait2354", "gait2354-clusters", "plugin-gait", "opensense"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  const Model model = LoadModel("lower-limb");
  for (const std::string& name : names) {
    const SensorMap map = LoadSensorMap(name);
    EXPECT_EQ(map.source, "builtin:" + name);
    EXPECT_EQ(map.model, "lower-limb") << name;
    EXPECT_NO_THROW(WithSensors(model, SensorSpecsFromMap(map, model))) << name;
  }
  // The built-in sensor sets are still found beside them.
  EXPECT_NO_THROW(LoadSensorSet("v1-markers"));
}

// --- Applying a map ------------------------------------------------------------------------

TEST(ApplySensorMap, RenamesSelectsAndTurnsIntoTheWorld) {
  const SensorMap map = Parse("  - {marker: A, name: Front, segment: Pelvis}\n  - {marker: C, segment: Pelvis}\n",
                              "data_frame: {up: +y, forward: +x}\n");
  std::vector<std::string> warnings;
  const Measurements m = ApplySensorMap(map, Markers({"A", "B", "C"}, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}}), nullptr, &warnings);
  ASSERT_EQ(m.sensor_names, (std::vector<std::string>{"Front", "C"}));
  // Data x forward → world y, data y up → world z, data z (right) → world x.
  EXPECT_LT((m.at(0, 0).p_world - Vec3(3, 1, 2)).norm(), 1e-15);
  EXPECT_LT((m.at(0, 1).p_world - Vec3(9, 7, 8)).norm(), 1e-15);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("1 data labels are not in the map and were left out (B)"));

  const SensorMap up_only = Parse("  - {marker: A, segment: Pelvis}\n", "data_frame: {up: +y}\n");
  EXPECT_LT((ApplySensorMap(up_only, Markers({"A"}, {{1, 2, 3}})).at(0, 0).p_world - Vec3(1, -3, 2)).norm(), 1e-15);
  const SensorMap down = Parse("  - {marker: A, segment: Pelvis}\n", "data_frame: {up: -z}\n");
  EXPECT_LT((ApplySensorMap(down, Markers({"A"}, {{1, 2, 3}})).at(0, 0).p_world - Vec3(1, -2, -3)).norm(), 1e-15);
}

TEST(ApplySensorMap, MissingLabelsAreListedWithCloseMatches) {
  const SensorMap map = Parse(
      "  - {marker: R.ASIS, segment: Pelvis}\n"
      "  - {marker: L.ASIS, segment: Pelvis}\n"
      "  - {marker: V.Sacral, segment: Pelvis}\n"
      "  - {marker: R.Knee.Lat, segment: RThigh, optional: true}\n");
  const Measurements data = Markers({"L_ASIS", "R.ASIS", "V.Sacrum", "Sternum"}, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(map, data); },
                               {"sensor map m.yaml: 2 of the labels it needs are not in the data",
                                "m.yaml:4: sensor 'L.ASIS': label 'L.ASIS' is not in the data; did you mean L_ASIS",
                                "m.yaml:5: sensor 'V.Sacral': label 'V.Sacral' is not in the data; did you mean V.Sacrum",
                                "optional: true"}));
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(map, Markers({"LASI", "RASI"}, {{0, 0, 0}, {0, 0, 0}})); },
                               {"none of the map's labels is there: is it the right map?", "LASI, RASI"}));
  // The optional sensor is left out with a warning.
  std::vector<std::string> warnings;
  const Measurements ok =
      ApplySensorMap(map, Markers({"R.ASIS", "L.ASIS", "V.Sacral"}, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}), nullptr, &warnings);
  EXPECT_EQ(ok.num_sensors(), 3u);
  ASSERT_FALSE(warnings.empty());
  EXPECT_THAT(warnings[0], HasSubstr("m.yaml:6: optional sensor 'R.Knee.Lat' left out"));
}

TEST(ApplySensorMap, WrongKindsAndRepeatedLabelsAreErrors) {
  Measurements imu = Markers({"pelvis_imu"}, {{0, 0, 0}});
  imu.kinds[0] = SensorKind::kOrientation;
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(Parse("  - {marker: pelvis_imu, segment: Pelvis}\n"), imu); },
                               {"m.yaml:3: sensor 'pelvis_imu': label 'pelvis_imu' is an orientation sensor in the data, "
                                "but marker needs positions"}));
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(Parse("  - {rigid_body: pelvis_imu, segment: Pelvis}\n"), imu); },
                               {"needs a combined (6-DOF) sensor"}));
  EXPECT_NO_THROW(ApplySensorMap(Parse("  - {imu: pelvis_imu, segment: Pelvis}\n"), imu));
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(Parse("  - {marker: A, segment: Pelvis}\n"), Markers({"A", "A"}, {{0, 0, 0}, {1, 1, 1}})); },
                               {"label 'A' appears more than once in the data"}));
}

TEST(ApplySensorMap, ViconSubjectPrefixesMatch) {
  const Measurements m =
      ApplySensorMap(Parse("  - {marker: LASI, segment: Pelvis}\n"), Markers({"P01:RASI", "P01:LASI"}, {{0, 0, 0}, {1, 2, 3}}));
  ASSERT_EQ(m.sensor_names, std::vector<std::string>{"LASI"});
  EXPECT_EQ(m.at(0, 0).p_world, Vec3(1, 2, 3));
  // Two subjects with the same marker: ambiguous, so not found.
  EXPECT_TRUE(ThrowsInputError([] { ApplySensorMap(Parse("  - {marker: LASI, segment: Pelvis}\n"),
                                                   Markers({"P01:LASI", "P02:LASI"}, {{0, 0, 0}, {1, 2, 3}})); },
                               {"label 'LASI' is not in the data"}));
}

// A rigid 4-marker cluster moving and turning: the virtual combined sensor follows it.
class ClusterTest : public ::testing::Test {
 protected:
  const std::vector<Vec3> layout_{{0.05, 0.0, 0.0}, {-0.04, 0.03, 0.01}, {0.0, -0.05, 0.02}, {0.01, 0.02, 0.06}};
  const SensorMap map_ = Parse("  - {name: Thigh, markers: [m0, m1, m2, m3], segment: RThigh}\n");

  static Pose Motion(int f) { return {ExpSO3(Vec3(0.3 * f, -0.1 * f, 0.2)), Vec3(0.1 * f, 0.5, 0.9 - 0.02 * f)}; }
  Measurements Trial(int frames, int first = 0) const {
    Measurements m;
    m.sensor_names = {"m0", "m1", "m2", "m3"};
    m.kinds.assign(4, SensorKind::kPosition);
    for (int f = 0; f < frames; ++f) {
      m.time_s.push_back(0.01 * f);
      for (const Vec3& p : layout_) m.samples.push_back(Sample{1.0, Motion(first + f) * p, Mat3::Identity()});
    }
    return m;
  }
};

TEST_F(ClusterTest, FollowsTheRigidMotionAndDropsOutBelowThreeMarkers) {
  Measurements raw = Trial(8);
  raw.at(5, 3).quality = 0.0;                            // 3 markers left: still a fit
  raw.at(6, 0).quality = raw.at(6, 1).quality = 0.0;     // 2 left: quality 0
  raw.at(7, 2).quality = 0.5;                            // the lowest quality is the cluster's
  std::vector<std::string> warnings;
  const Measurements m = ApplySensorMap(map_, raw, nullptr, &warnings);
  ASSERT_EQ(m.num_sensors(), 1u);
  EXPECT_EQ(m.kinds[0], SensorKind::kCombined);
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : layout_) centroid += p / 4.0;
  const Pose S0{m.at(0, 0).R_world, m.at(0, 0).p_world};
  for (int f = 0; f < 8; ++f) {
    const Sample& s = m.at(static_cast<std::size_t>(f), 0);
    if (f == 6) {
      EXPECT_EQ(s.quality, 0.0);
      continue;
    }
    EXPECT_EQ(s.quality, f == 7 ? 0.5 : 1.0) << f;
    EXPECT_LT((s.p_world - Motion(f) * centroid).norm(), kExact_m) << f;  // origin at the centroid
    const Mat3 relative = s.R_world * S0.R.transpose(), expected = Motion(f).R * Motion(0).R.transpose();
    EXPECT_LT((relative - expected).norm(), 1e-9) << f;
  }
  ASSERT_FALSE(warnings.empty());
  EXPECT_THAT(warnings[0], HasSubstr("cluster 'Thigh' has quality 0 in 1 frames"));
}

// The cluster frame is defined by the markers alone: a layout from another trial (a
// static trial, in another posture) gives the same sensor poses.
TEST_F(ClusterTest, AReferenceTrialGivesTheSameFrame) {
  const Measurements walk = Trial(5), reference = Trial(3, 7);
  const Measurements own = ApplySensorMap(map_, walk), from_ref = ApplySensorMap(map_, walk, &reference);
  for (std::size_t f = 0; f < 5; ++f) {
    EXPECT_LT((own.at(f, 0).R_world - from_ref.at(f, 0).R_world).norm(), 1e-9);
    EXPECT_LT((own.at(f, 0).p_world - from_ref.at(f, 0).p_world).norm(), kExact_m);
  }
  Measurements none_complete = Trial(2);
  none_complete.at(0, 1).quality = none_complete.at(1, 2).quality = 0.0;
  EXPECT_TRUE(ThrowsInputError([&] { ApplySensorMap(map_, none_complete); },
                               {"m.yaml:3: cluster 'Thigh': no frame", "has all of its markers (m0, m1, m2, m3) present"}));
}

// --- Sensor specs and the first-approximation placement ------------------------------------

TEST(SensorSpecsFromMap, UnknownSegmentsHaveCloseMatches) {
  const Model model = LoadModel("lower-limb");
  EXPECT_TRUE(ThrowsInputError([&] { SensorSpecsFromMap(Parse("  - {marker: A, segment: Pelvs}\n"), model); },
                               {"m.yaml:3: sensor 'A': model 'lower-limb' has no segment 'Pelvs'; did you mean Pelvis?"}));
  const auto specs = SensorSpecsFromMap(Parse("  - {marker: A, segment: Pelvis, position: [0.1, 0.2, 0.3]}\n"
                                              "  - {imu: B, segment: RFoot}\n"),
                                        model);
  ASSERT_EQ(specs.size(), 2u);
  EXPECT_EQ(specs[0].kind, "position");
  EXPECT_EQ(specs[0].X_segment_sensor.p, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(specs[1].kind, "orientation");
  EXPECT_EQ(specs[1].at.line, 4);
}

// Virtual markers of the lower-limb model with the v3-clusters set, in a posture; a map
// that gives their positions as "approximate" (exactly, or 1 cm off).
class PlacementTest : public ::testing::Test {
 protected:
  PlacementTest() : model_(LoadModel("lower-limb", "v3-clusters")), bare_(WithSensors(model_, {})) {
    State state = State::Reference(model_);
    SetRootPose(model_, {ExpSO3(Vec3(0.05, -0.1, 0.7)), Vec3(0.3, -0.2, 0.95)}, state);
    for (std::size_t j = 0; j < state.R_jointP_jointC.size(); ++j) {
      state.R_jointP_jointC[j] = ExpSO3(Vec3(0.3 + 0.05 * j, -0.1, 0.05 * j));
    }
    KinematicsData kd(model_);
    CalcForwardKinematics(model_, state, kd);
    truth_ = kd.X_world_segment;
    for (std::size_t s = 0; s < model_.sensors().size(); ++s) {
      labels_.push_back(model_.sensors()[s].name);
      world_.push_back(SensorPose(model_, kd, static_cast<int>(s)).p);
    }
  }
  SensorMap Map(double offset_m, const std::string& extra = "") const {
    std::string text;
    for (const Sensor& s : model_.sensors()) {
      const double i = static_cast<double>(text.size());  // varies from sensor to sensor
      const Vec3 p = s.X_segment_sensor.p + offset_m * Vec3(std::sin(i), std::cos(2.0 * i), 0.5);
      text += fmt::format("  - {{marker: {}, segment: {}, placement: approximate, position: [{:.17g}, {:.17g}, {:.17g}]}}\n",
                          s.name, model_.segments()[static_cast<std::size_t>(s.segment)].name, p.x(), p.y(), p.z());
    }
    return Parse(text + extra);
  }
  Model model_, bare_;
  std::vector<Pose> truth_;
  std::vector<std::string> labels_;
  std::vector<Vec3> world_;
};

TEST_F(PlacementTest, ExactNominalPositionsRecoverPostureAndPlacement) {
  const SensorMap map = Map(0.0);
  const Measurements data = ApplySensorMap(map, Markers(labels_, world_, 3));
  const FramePlacement p = PlaceSensorsFromFrame(bare_, map, data);
  EXPECT_EQ(p.frame, 0u);
  ASSERT_EQ(p.sensors.size(), model_.sensors().size());
  for (std::size_t s = 0; s < p.sensors.size(); ++s) {
    EXPECT_LT((p.sensors[s].X_segment_sensor.p - model_.sensors()[s].X_segment_sensor.p).norm(), kExact_m) << labels_[s];
  }
  for (std::size_t seg = 0; seg < truth_.size(); ++seg) {
    EXPECT_LT(p.segment_fit_rms_m[seg], kExact_m);
    EXPECT_LT((p.X_world_segment[seg].p - truth_[seg].p).norm(), kExact_m);
    EXPECT_LT((p.X_world_segment[seg].R - truth_[seg].R).norm(), 1e-9);
  }
  ASSERT_FALSE(p.notes.empty());
  EXPECT_THAT(p.notes[0], HasSubstr("placed 21 sensors"));
  EXPECT_THAT(p.notes[0], HasSubstr("not calibration"));
}

// With wrong nominal positions the posture is off, but joints stay closed and the frame
// used fits exactly with the placed sensors; a calibrate-only marker is placed too.
TEST_F(PlacementTest, ApproximatePositionsGiveAClosedPostureThatFitsTheFrame) {
  labels_.push_back("Extra");
  world_.push_back(world_[4] + Vec3(0.01, 0.02, 0.0));
  const SensorMap map = Map(0.01, "  - {marker: Extra, segment: LThigh}\n");
  const Measurements data = ApplySensorMap(map, Markers(labels_, world_, 2));
  const FramePlacement p = PlaceSensorsFromFrame(bare_, map, data, 1);
  EXPECT_EQ(p.frame, 1u);
  const Model placed = WithSensors(bare_, p.sensors);
  for (const Joint& j : placed.joints()) {
    const Vec3 parent = p.X_world_segment[static_cast<std::size_t>(j.parent)] * j.X_parent_jointP.p;
    const Vec3 child = p.X_world_segment[static_cast<std::size_t>(j.child)] * j.X_child_jointC.p;
    EXPECT_LT((parent - child).norm(), kExact_m) << j.name;
  }
  for (std::size_t s = 0; s < placed.sensors().size(); ++s) {
    const Sensor& sensor = placed.sensors()[s];
    EXPECT_LT((p.X_world_segment[static_cast<std::size_t>(sensor.segment)] * sensor.X_segment_sensor.p - world_[s]).norm(), kExact_m)
        << sensor.name;
  }
  EXPECT_GT(p.segment_fit_rms_m[0], 0.0);
}

TEST_F(PlacementTest, UnplaceableSensorsAreErrors) {
  // Calibrate-only markers everywhere: the root cannot be fitted.
  std::string text;
  for (const std::string& l : labels_) text += "  - {marker: " + l + ", segment: Pelvis}\n";
  const SensorMap none = Parse(text);
  EXPECT_TRUE(ThrowsInputError([&] { PlaceSensorsFromFrame(bare_, none, ApplySensorMap(none, Markers(labels_, world_))); },
                               {"cannot fit the root segment 'Pelvis'", "placement given or approximate"}));
  // A calibrate-only IMU without a valid sample in the frame used.
  const SensorMap with_imu = Map(0.0, "  - {imu: IMU, segment: RFoot}\n");
  Measurements raw = Markers(labels_, world_);
  raw.sensor_names.push_back("IMU");
  raw.kinds.push_back(SensorKind::kOrientation);
  raw.samples.push_back(Sample{0.0, Vec3::Zero(), Mat3::Identity()});  // never valid
  EXPECT_TRUE(ThrowsInputError([&] { PlaceSensorsFromFrame(bare_, with_imu, ApplySensorMap(with_imu, raw)); },
                               {"1 sensors have no placement", "sensor 'IMU' (placement calibrate): it has no valid sample"}));
}

TEST_F(PlacementTest, ModelWithMapSensorsKeepsGivenPlacements) {
  std::string text;
  for (const Sensor& s : model_.sensors()) {
    text += fmt::format("  - {{marker: {}, segment: {}, position: [{}, {}, {}]}}\n", s.name,
                        model_.segments()[static_cast<std::size_t>(s.segment)].name, s.X_segment_sensor.p.x(),
                        s.X_segment_sensor.p.y(), s.X_segment_sensor.p.z());
  }
  const SensorMap map = Parse(text);
  std::vector<std::string> notes;
  const Model m = ModelWithMapSensors(bare_, map, ApplySensorMap(map, Markers(labels_, world_)), &notes);
  EXPECT_TRUE(notes.empty());  // all given: nothing placed
  ASSERT_EQ(m.sensors().size(), model_.sensors().size());
  EXPECT_EQ(m.sensors()[5].X_segment_sensor.p, model_.sensors()[5].X_segment_sensor.p);
}

// --- Real files with the built-in maps ----------------------------------------------------

std::vector<bool> EverPresent(const Measurements& m) {
  std::vector<bool> present(m.num_sensors(), false);
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t s = 0; s < m.num_sensors(); ++s) present[s] = present[s] || m.at(f, s).valid();
  }
  return present;
}

// The model with the map's sensors for `data`; checks the sensor count per segment.
Model MappedModel(const SensorMap& map, const Measurements& data, std::size_t min_per_limb_segment,
                  std::size_t min_on_pelvis) {
  const Model model = WithSensors(LoadModel("lower-limb"), SensorSpecsFromMap(map, LoadModel("lower-limb"), &data));
  for (std::size_t seg = 0; seg < model.segments().size(); ++seg) {
    const std::size_t n = model.SensorsOn(static_cast<int>(seg)).size();
    EXPECT_GE(n, seg == 0 ? min_on_pelvis : min_per_limb_segment) << model.segments()[seg].name;
  }
  return model;
}

TEST(RealData, Gait2354WalkMapsOntoTheLowerLimbModel) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const SensorMap map = LoadSensorMap("gait2354");
  std::vector<std::string> warnings;
  const Measurements data = ApplySensorMap(map, LoadMeasurements(path), nullptr, &warnings);
  EXPECT_EQ(data.num_sensors(), 27u);  // 3 pelvis, 3 per thigh and shank, 6 per foot
  EXPECT_EQ(data.num_frames(), 151u);
  const Model model = MappedModel(map, data, 3, 3);
  const ObservabilityReport obs = CheckObservability(model, EverPresent(data));
  EXPECT_TRUE(obs.AllObservable()) << (obs.unobserved.empty() ? "" : obs.unobserved[0].message);
  // Turned into kinefit's world: up is z (the pelvis about 1 m up), right is +x, forward +y.
  const auto at = [&](const char* name) { return data.at(0, static_cast<std::size_t>(data.FindSensor(name))).p_world; };
  EXPECT_NEAR(at("R.ASIS").z(), 1.05, 0.05);
  EXPECT_GT(at("R.ASIS").x() - at("L.ASIS").x(), 0.2);
  EXPECT_GT(at("R.Toe.Tip").y() - at("R.Heel").y(), 0.2);
}

TEST(RealData, Gait2354StaticTrialMapsKneeAndAnkleMarkersToo) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_static.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const Measurements data = ApplySensorMap(LoadSensorMap("gait2354"), LoadMeasurements(path));
  EXPECT_EQ(data.num_sensors(), 35u);
  MappedModel(LoadSensorMap("gait2354"), data, 3, 3);
}

TEST(RealData, Gait2354ClustersAreVirtualCombinedSensors) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const Measurements data = ApplySensorMap(LoadSensorMap("gait2354-clusters"), LoadMeasurements(path));
  ASSERT_EQ(data.num_sensors(), 7u);
  for (std::size_t s = 0; s < 7; ++s) {
    EXPECT_EQ(data.kinds[s], SensorKind::kCombined);
    int valid = 0;
    for (std::size_t f = 0; f < data.num_frames(); ++f) {
      valid += data.at(f, s).valid();
      if (data.at(f, s).valid()) ASSERT_TRUE(IsRotation(data.at(f, s).R_world, 1e-9));
    }
    EXPECT_EQ(valid, 151) << data.sensor_names[s];
  }
  const Model model = MappedModel(LoadSensorMap("gait2354-clusters"), data, 1, 1);
  EXPECT_TRUE(CheckObservability(model).AllObservable());
}

TEST(RealData, PluginGaitTrialsMapOntoTheLowerLimbModel) {
  const auto movement = testing::SharedData("gait/pycgm-plugin-gait/Movement_trial.c3d");
  KINEFIT_REQUIRE_SHARED(movement);
  const SensorMap map = LoadSensorMap("plugin-gait");
  for (const char* file : {"gait/pycgm-plugin-gait/Movement_trial.c3d", "gait/pycgm-plugin-gait/Static_trial.c3d"}) {
    const Measurements data = ApplySensorMap(map, LoadMeasurements(testing::SharedData(file)));
    EXPECT_EQ(data.num_sensors(), 16u) << file;  // LASI, RASI, LPSI, RPSI and 2 per limb segment
    const Model model = MappedModel(map, data, 2, 4);
    const ObservabilityReport obs = CheckObservability(model, EverPresent(data));
    EXPECT_TRUE(obs.AllObservable()) << file << ": " << (obs.unobserved.empty() ? "" : obs.unobserved[0].message);
  }
}

TEST(RealData, LowerLimbCalibrationFilesCarryThreeMarkersPerSegment) {
  const auto path = testing::SharedData("calibration/lower-limb-functional/anatomical_posture.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const Measurements data = ApplySensorMap(LoadSensorMap("plugin-gait"), LoadMeasurements(path));
  EXPECT_EQ(data.num_sensors(), 32u);  // no SACR; every extra marker
  MappedModel(LoadSensorMap("plugin-gait"), data, 3, 4);
}

TEST(RealData, OpenSenseImusMapOntoTheLowerLimbSegments) {
  const auto path = testing::SharedData("imu/opensense/walking_orientations.sto");
  KINEFIT_REQUIRE_SHARED(path);
  const SensorMap map = LoadSensorMap("opensense");
  std::vector<std::string> warnings;
  const Measurements raw = LoadMeasurements(path);
  const Measurements data = ApplySensorMap(map, raw, nullptr, &warnings);
  ASSERT_EQ(data.num_sensors(), 7u);
  ASSERT_FALSE(warnings.empty());
  EXPECT_THAT(warnings.back(), HasSubstr("(torso_imu)"));
  const Model model = WithSensors(LoadModel("lower-limb"), SensorSpecsFromMap(map, LoadModel("lower-limb"), &data));
  for (const char* pair : {"pelvis_imu:Pelvis", "femur_r_imu:RThigh", "tibia_l_imu:LLowerLeg", "calcn_r_imu:RFoot"}) {
    const std::string s(pair), sensor = s.substr(0, s.find(':')), segment = s.substr(s.find(':') + 1);
    const int k = model.FindSensor(sensor);
    ASSERT_GE(k, 0) << sensor;
    EXPECT_EQ(model.sensors()[static_cast<std::size_t>(k)].kind, SensorKind::kOrientation);
    EXPECT_EQ(model.segments()[static_cast<std::size_t>(model.sensors()[static_cast<std::size_t>(k)].segment)].name, segment);
    const std::size_t r = static_cast<std::size_t>(raw.FindSensor(sensor));
    EXPECT_LT((data.at(100, static_cast<std::size_t>(data.FindSensor(sensor))).R_world - raw.at(100, r).R_world).norm(), 1e-15);
  }
  // Orientation sensors alone never fix the position (thesis 5.3).
  const ObservabilityReport obs = CheckObservability(model);
  EXPECT_FALSE(obs.AllObservable());
  EXPECT_EQ(obs.num_dof - obs.rank, 3);
}

TEST(RealData, Gait2354FirstFramePlacementFitsTheGenericModel) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const SensorMap map = LoadSensorMap("gait2354");
  const Measurements data = ApplySensorMap(map, LoadMeasurements(path));
  const Model generic = LoadModel("lower-limb");
  const FramePlacement p = PlaceSensorsFromFrame(generic, map, data);
  EXPECT_EQ(p.frame, 0u);
  ASSERT_EQ(p.sensors.size(), 27u);
  // The map's positions come from the subject's OpenSim model, the segment lengths from
  // the generic one (thigh 0.41 vs 0.45 m, shank 0.34 vs 0.43 m): the pelvis fits within
  // millimetres, the limbs drift off down the chain (feet 13-16 cm at frame 0).
  EXPECT_LT(p.segment_fit_rms_m[0], 0.01);
  for (std::size_t seg = 0; seg < generic.segments().size(); ++seg) {
    EXPECT_GE(p.segment_fit_rms_m[seg], 0.0) << generic.segments()[seg].name;  // every segment fitted
    EXPECT_LT(p.segment_fit_rms_m[seg], 0.2) << generic.segments()[seg].name;
  }
  // The pelvis is upright in kinefit's world: its 3-axis close to world z.
  EXPECT_GT(p.X_world_segment[0].R(2, 2), 0.95);
}

}  // namespace
}  // namespace kinefit
