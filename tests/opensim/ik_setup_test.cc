// OpenSim tool setups: the shared Setup_IK.xml files with their tasks and weights, the
// OpenSense setups, relative paths resolved against the setup's folder, and errors that
// name the element and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <string>

#include "kinefit/common/files.h"
#include "kinefit/opensim/ik_setup.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;
using kinefit::testing::ThrowsInputError;

const IkMarkerTask* Marker(const IkSetup& s, const std::string& name) {
  for (const auto& t : s.marker_tasks) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

TEST(IkSetup, Gait2354SetupHasItsTasksWeightsAndPaths) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_Setup_IK.xml");
  KINEFIT_REQUIRE_SHARED(path);
  const IkSetup s = ReadIkSetup(path.string());
  const auto dir = path.parent_path();
  EXPECT_EQ(s.name, "subject01");
  EXPECT_EQ(s.model_file, dir / "subject01_simbody.osim");
  EXPECT_EQ(s.marker_file, dir / "subject01_walk1.trc");
  EXPECT_TRUE(std::filesystem::exists(s.model_file));
  EXPECT_TRUE(std::filesystem::exists(s.marker_file));
  EXPECT_TRUE(s.coordinate_file.empty());
  EXPECT_EQ(s.output_motion_file, dir / "subject01_walk1_ik.mot");
  EXPECT_EQ(s.t_begin_s, 0.4);
  EXPECT_EQ(s.t_end_s, 1.6);
  EXPECT_EQ(s.accuracy, 1e-5);
  EXPECT_EQ(s.constraint_weight, 20.0);
  EXPECT_EQ(s.results_directory, dir);
  EXPECT_EQ(s.marker_tasks.size(), 31u);  // MANIFEST: 31 weighted marker tasks
  // Subtalar and MTP held at their defaults (weight 1000 each).
  ASSERT_EQ(s.coordinate_tasks.size(), 4u);
  EXPECT_EQ(s.coordinate_tasks[3].name, "mtp_angle_l");
  EXPECT_EQ(s.coordinate_tasks[3].weight, 1000.0);
  EXPECT_EQ(s.coordinate_tasks[3].value_type, CoordinateValueType::kDefaultValue);
  ASSERT_TRUE(Marker(s, "Sternum"));
  EXPECT_EQ(Marker(s, "Sternum")->weight, 1.0);
  EXPECT_EQ(Marker(s, "R.Acromium")->weight, 0.5);
  EXPECT_EQ(Marker(s, "Top.Head")->weight, 0.1);
  EXPECT_EQ(Marker(s, "R.ASIS")->weight, 10.0);
  EXPECT_EQ(Marker(s, "V.Sacral")->weight, 10.0);
  EXPECT_TRUE(Marker(s, "R.ASIS")->apply);
  EXPECT_GT(s.lines.at("model_file"), 1);
}

TEST(IkSetup, Gait2392SetupHasCoordinateTasks) {
  const auto path = SharedData("opensim/gait2392/subject01_Setup_IK.xml");
  KINEFIT_REQUIRE_SHARED(path);
  const IkSetup s = ReadIkSetup(path.string());
  EXPECT_EQ(s.marker_tasks.size(), 31u);
  ASSERT_EQ(s.coordinate_tasks.size(), 4u);
  EXPECT_EQ(s.coordinate_tasks[0].name, "subtalar_angle_r");
  EXPECT_EQ(s.coordinate_tasks[1].name, "mtp_angle_r");
  for (const auto& t : s.coordinate_tasks) {
    EXPECT_TRUE(t.apply);
    EXPECT_EQ(t.weight, 1000.0);
    EXPECT_EQ(t.value_type, CoordinateValueType::kDefaultValue);
  }
  EXPECT_EQ(s.t_begin_s, 0.5);
  EXPECT_EQ(s.t_end_s, 2.5);
  EXPECT_TRUE(s.report_errors);
  EXPECT_EQ(s.results_directory, path.parent_path());  // "./"
  // This folder holds no .trc: the caller reports it with the field's line.
  EXPECT_FALSE(std::filesystem::exists(s.marker_file));
  EXPECT_GT(s.lines.at("marker_file"), 1);
}

TEST(IkSetup, OpenSenseSetupsParse) {
  const auto ik_path = SharedData("imu/opensense/imuInverseKinematics_Setup.xml");
  const auto placer_path = SharedData("imu/opensense/imuPlacer_Setup.xml");
  KINEFIT_REQUIRE_SHARED(ik_path);
  const ImuIkSetup ik = ReadImuIkSetup(ik_path.string());
  EXPECT_EQ(ik.t_begin_s, 10.5);
  EXPECT_EQ(ik.t_end_s, 17.0);
  EXPECT_EQ(ik.sensor_to_opensim_rotations, Vec3(-1.5707963267948966, 0, 0));
  EXPECT_EQ(ik.orientations_file, ik_path.parent_path() / "walking_orientations.sto");
  EXPECT_EQ(ik.output_motion_file, ik_path.parent_path() / "walking_motion.sto");
  EXPECT_FALSE(ik.report_errors);
  EXPECT_TRUE(ik.model_file.empty());
  const ImuPlacerSetup placer = ReadImuPlacerSetup(placer_path.string());
  EXPECT_EQ(placer.base_imu_label, "torso_imu");
  EXPECT_EQ(placer.base_heading_axis, "z");
  EXPECT_EQ(placer.sensor_to_opensim_rotations, Vec3(-1.5707963267948966, 0, 0));
  EXPECT_EQ(placer.orientation_file_for_calibration, placer_path.parent_path() / "placement_orientations.sto");
}

std::string IkDoc(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n<InverseKinematicsTool name=\"t\">\n" + body +
         "</InverseKinematicsTool>\n</OpenSimDocument>\n";
}

TEST(IkSetup, HandWrittenSetupWithEveryField) {
  const IkSetup s = ParseIkSetup(IkDoc(R"(<model_file>../m.osim</model_file>
<marker_file>/abs/walk.trc</marker_file>
<coordinate_file>Unassigned</coordinate_file>
<time_range>1 2</time_range>
<accuracy>1e-6</accuracy>
<constraint_weight>Inf</constraint_weight>
<report_errors>false</report_errors>
<report_marker_locations>True</report_marker_locations>
<results_directory>out</results_directory>
<output_motion_file>r.mot</output_motion_file>
<IKTaskSet><objects>
<IKMarkerTask name="A"><apply>false</apply><weight>2</weight></IKMarkerTask>
<IKCoordinateTask name="q"><apply>true</apply><weight>5</weight><value_type>manual_value</value_type><value>0.3</value></IKCoordinateTask>
<IKCoordinateTask name="r"><apply>false</apply><value_type>from_file</value_type></IKCoordinateTask>
</objects><groups/></IKTaskSet>
)"),
                                 "/data/setups/s.xml");
  EXPECT_EQ(s.model_file, std::filesystem::path("/data/m.osim"));
  EXPECT_EQ(s.marker_file, std::filesystem::path("/abs/walk.trc"));
  EXPECT_TRUE(s.coordinate_file.empty());
  EXPECT_EQ(s.results_directory, std::filesystem::path("/data/setups/out"));
  EXPECT_EQ(s.output_motion_file, std::filesystem::path("/data/setups/r.mot"));
  EXPECT_EQ(s.constraint_weight, std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.accuracy, 1e-6);
  EXPECT_FALSE(s.report_errors);
  EXPECT_TRUE(s.report_marker_locations);
  ASSERT_EQ(s.marker_tasks.size(), 1u);
  EXPECT_FALSE(s.marker_tasks[0].apply);
  EXPECT_EQ(s.marker_tasks[0].weight, 2.0);
  EXPECT_EQ(s.marker_tasks[0].line, 15);
  ASSERT_EQ(s.coordinate_tasks.size(), 2u);
  EXPECT_EQ(s.coordinate_tasks[0].value_type, CoordinateValueType::kManualValue);
  EXPECT_EQ(s.coordinate_tasks[0].value, 0.3);
  EXPECT_EQ(s.coordinate_tasks[0].weight, 5.0);
  EXPECT_EQ(s.coordinate_tasks[1].value_type, CoordinateValueType::kFromFile);
  EXPECT_EQ(s.coordinate_tasks[1].weight, 1.0);
}

// OpenSim reads an object property from its own file when it has a file attribute.
TEST(IkSetup, TaskSetInItsOwnFile) {
  const auto dir = kinefit::testing::ScratchDir();
  WriteFileAtomic(dir / "tasks.xml", "<OpenSimDocument Version=\"30000\">\n<IKTaskSet name=\"t\"><objects>\n"
                                     "<IKMarkerTask name=\"RASI\"><weight>7</weight></IKMarkerTask>\n"
                                     "<IKMarkerTask name=\"LASI\"><wieght>7</wieght></IKMarkerTask>\n"
                                     "</objects></IKTaskSet>\n</OpenSimDocument>\n");
  WriteFileAtomic(dir / "good.xml", "<OpenSimDocument Version=\"30000\">\n<IKTaskSet><objects>\n"
                                    "<IKMarkerTask name=\"RASI\"><weight>7</weight></IKMarkerTask>\n"
                                    "</objects></IKTaskSet>\n</OpenSimDocument>\n");
  const IkSetup s = ParseIkSetup(IkDoc("<IKTaskSet file=\"good.xml\"/>\n"), (dir / "setup.xml").string());
  ASSERT_EQ(s.marker_tasks.size(), 1u);
  EXPECT_EQ(s.marker_tasks[0].name, "RASI");
  EXPECT_EQ(s.marker_tasks[0].weight, 7.0);
  // Errors in the task file name that file and line.
  EXPECT_TRUE(ThrowsInputError([&] { ParseIkSetup(IkDoc("<IKTaskSet file=\"tasks.xml\"/>\n"), (dir / "setup.xml").string()); },
                               {"tasks.xml:4:", "<wieght>"}));
  EXPECT_TRUE(ThrowsInputError([&] { ParseIkSetup(IkDoc("<IKTaskSet file=\"none.xml\"/>\n"), (dir / "setup.xml").string()); },
                               {"setup.xml:4:", "none.xml does not exist"}));
}

TEST(IkSetup, UnknownFieldsAndBadValuesNameElementAndLine) {
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup(IkDoc("<model_file>m.osim</model_file>\n<markerfile>w.trc</markerfile>\n"), "s.xml"); },
                               {"s.xml:5:", "<markerfile>", "did you mean <marker_file>"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseIkSetup(IkDoc("<IKTaskSet><objects>\n<IKMarkerTask name=\"A\"><wieght>1</wieght></IKMarkerTask>\n</objects></IKTaskSet>\n"), "s.xml"); },
      {"s.xml:5:", "<wieght>", "<weight>"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseIkSetup(IkDoc("<IKTaskSet><objects>\n<IKCoordinateTask name=\"q\"><value_type>fixed</value_type></IKCoordinateTask>\n</objects></IKTaskSet>\n"), "s.xml"); },
      {"s.xml:5:", "'fixed'", "manual_value"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseIkSetup(IkDoc("<IKTaskSet><objects>\n<IKCoordinateTask name=\"q\"><value_type>from_file</value_type></IKCoordinateTask>\n</objects></IKTaskSet>\n"), "s.xml"); },
      {"s.xml:5:", "'q'", "from_file", "<coordinate_file>"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup(IkDoc("<time_range>2 1</time_range>\n"), "s.xml"); },
                               {"s.xml:4:", "time_range"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup(IkDoc("<accuracy>fast</accuracy>\n"), "s.xml"); },
                               {"s.xml:4:", "'fast'"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup(IkDoc("<report_errors>yes</report_errors>\n"), "s.xml"); },
                               {"s.xml:4:", "true or false"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup("<OpenSimDocument><ScaleTool/></OpenSimDocument>", "s.xml"); },
                               {"s.xml:1:", "not an InverseKinematicsTool setup"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseIkSetup("<OpenSimDocument>\n<InverseKinematicsTool>\n", "s.xml"); },
                               {"s.xml:", "malformed XML"}));
}

}  // namespace
}  // namespace kinefit::opensim

namespace kinefit::opensim {
namespace {

TEST(IkSetup, ImuIkSetupWithOrientationWeights) {
  const ImuIkSetup s = ParseImuIkSetup(R"(<OpenSimDocument Version="40000">
<IMUInverseKinematicsTool name="imu">
<model_file>model.osim</model_file>
<orientations_file>walk.sto</orientations_file>
<sensor_to_opensim_rotations>0 0 1.5</sensor_to_opensim_rotations>
<OrientationWeightSet><objects>
<OrientationWeight name="pelvis_imu"><weight>2</weight></OrientationWeight>
<OrientationWeight name="torso_imu"/>
</objects><groups/></OrientationWeightSet>
</IMUInverseKinematicsTool>
</OpenSimDocument>
)",
                                       "/lab/imu/setup.xml");
  EXPECT_EQ(s.name, "imu");
  EXPECT_EQ(s.model_file, std::filesystem::path("/lab/imu/model.osim"));
  EXPECT_EQ(s.sensor_to_opensim_rotations, Vec3(0, 0, 1.5));
  ASSERT_EQ(s.orientation_weights.size(), 2u);
  EXPECT_EQ(s.orientation_weights[0].name, "pelvis_imu");
  EXPECT_EQ(s.orientation_weights[0].weight, 2.0);
  EXPECT_EQ(s.orientation_weights[1].weight, 1.0);
  EXPECT_EQ(s.orientation_weights[1].line, 8);
  EXPECT_TRUE(kinefit::testing::ThrowsInputError(
      [] {
        ParseImuPlacerSetup("<OpenSimDocument>\n<IMUPlacer>\n<base_heading_axis>w</base_heading_axis>\n</IMUPlacer>"
                            "</OpenSimDocument>",
                            "p.xml");
      },
      {"p.xml:3:", "base_heading_axis", "-z"}));
}

// Both tools (IK and OpenSense's IMU IK) say when a finite constraint_weight meets a
// coupled model, with the setup's line; infinite weights and uncoupled models say nothing.
TEST(IkSetup, FiniteConstraintWeightNoteNamesTheLineForBothTools) {
  const ImuIkSetup s = ParseImuIkSetup(R"(<OpenSimDocument Version="40000">
<IMUInverseKinematicsTool name="imu">
<model_file>model.osim</model_file>
<constraint_weight>20</constraint_weight>
</IMUInverseKinematicsTool>
</OpenSimDocument>
)",
                                       "/lab/imu/setup.xml");
  const std::optional<std::string> note = ConstraintWeightNote(s, 2);
  ASSERT_TRUE(note.has_value());
  EXPECT_THAT(*note, ::testing::HasSubstr("/lab/imu/setup.xml:4: <constraint_weight> 20 is not modelled"));
  EXPECT_THAT(*note, ::testing::HasSubstr("couplers (2) exactly"));
  EXPECT_FALSE(ConstraintWeightNote(s, 0).has_value());
  ImuIkSetup exact = s;
  exact.constraint_weight = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ConstraintWeightNote(exact, 2).has_value());
}

}  // namespace
}  // namespace kinefit::opensim
