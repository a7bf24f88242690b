// Hand-written .osim documents, one feature each, against the spec OpenSim's semantics
// give them (docs/opensim.md): every joint type, every function kind, frames, couplers,
// markers, both layouts, and the errors.
#include <gtest/gtest.h>

#include <numbers>

#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::ThrowsInputError;

// A 4.x model: bodies a, b, c; `joints` inside the JointSet, then the other sets.
std::string Osim4(const std::string& joints, const std::string& constraints = "", const std::string& markers = "",
                  const std::string& gravity = "0 -9.80665 0") {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
         "<OpenSimDocument Version=\"40000\">\n"
         "<Model name=\"m\">\n"
         "<gravity>" + gravity + "</gravity>\n"
         "<Ground name=\"ground\"/>\n"
         "<BodySet name=\"bodyset\"><objects>\n"
         "<Body name=\"a\"/>\n<Body name=\"b\"/>\n<Body name=\"c\"><components><PhysicalOffsetFrame name=\"c_imu\">"
         "<socket_parent>..</socket_parent><translation>0 0 0.5</translation></PhysicalOffsetFrame></components></Body>\n"
         "</objects></BodySet>\n"
         "<JointSet name=\"jointset\"><objects>\n" + joints + "</objects></JointSet>\n"
         "<ConstraintSet name=\"constraintset\"><objects>\n" + constraints + "</objects></ConstraintSet>\n"
         "<MarkerSet name=\"markerset\"><objects>\n" + markers + "</objects></MarkerSet>\n"
         "<ForceSet name=\"forceset\"><objects><Thelen2003Muscle name=\"m1\"/></objects></ForceSet>\n"
         "<ProbeSet name=\"probeset\"><objects/></ProbeSet>\n"
         "</Model>\n</OpenSimDocument>\n";
}

// A joint of `type` from `parent` to `child`, with `body` (coordinates, frames, ...).
std::string Joint(const std::string& type, const std::string& name, const std::string& parent,
                  const std::string& child, const std::string& body = "") {
  return "<" + type + " name=\"" + name + "\">\n<socket_parent_frame>" + parent +
         "</socket_parent_frame>\n<socket_child_frame>" + child + "</socket_child_frame>\n" + body + "</" + type +
         ">\n";
}

std::string Coordinate(const std::string& name, const std::string& extra = "") {
  return "<Coordinate name=\"" + name + "\">" + extra + "</Coordinate>\n";
}

// The three bodies in a chain: ground -free- a, then `joint_ab` from a to b, weld b-c.
std::string Chain(const std::string& joint_ab) {
  return Joint("FreeJoint", "root", "/ground", "/bodyset/a") + joint_ab +
         Joint("WeldJoint", "weld", "/bodyset/b", "/bodyset/c");
}

Mat3 Xyz(double a, double b, double c) {
  return (Eigen::AngleAxisd(a, Vec3::UnitX()) * Eigen::AngleAxisd(b, Vec3::UnitY()) *
          Eigen::AngleAxisd(c, Vec3::UnitZ()))
      .toRotationMatrix();
}

const JointSpec& JointNamed(const OsimModel& m, const std::string& name) {
  for (const auto& j : m.spec.joints) {
    if (j.name == name) return j;
  }
  throw std::runtime_error("no joint " + name);
}

std::vector<std::string> Names(const std::vector<CoordinateSpec>& coordinates) {
  std::vector<std::string> out;
  for (const auto& c : coordinates) out.push_back(c.name);
  return out;
}

TEST(OsimModel, PinJointBetweenOffsetFramesWithItsCoordinate) {
  const std::string pin = Joint(
      "PinJoint", "pin", "a_offset", "b_offset",
      "<coordinates>" +
          Coordinate("q", "<default_value>0.25</default_value><range>-1 2</range><clamped>true</clamped>"
                          "<locked>true</locked>") +
          "</coordinates>\n<frames>\n"
          "<PhysicalOffsetFrame name=\"a_offset\"><socket_parent>/bodyset/a</socket_parent>"
          "<translation>0.1 0.2 0.3</translation><orientation>0.3 -0.2 0.1</orientation></PhysicalOffsetFrame>\n"
          "<PhysicalOffsetFrame name=\"b_offset\"><socket_parent>/bodyset/b</socket_parent>"
          "<translation>0 -0.4 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>\n"
          "</frames>\n");
  const OsimModel m = ParseOsim(Osim4(Chain(pin)), "m.osim");
  const JointSpec& j = JointNamed(m, "pin");
  EXPECT_EQ(j.type, "revolute");
  EXPECT_EQ(j.parent, "a");
  EXPECT_EQ(j.child, "b");
  ASSERT_EQ(j.axes.size(), 1u);
  EXPECT_EQ(j.axes[0], Vec3::UnitZ());  // PinJoint: about the joint frames' z
  EXPECT_LT((j.X_parent_jointP.R - Xyz(0.3, -0.2, 0.1)).norm(), 1e-15);
  EXPECT_EQ(j.X_parent_jointP.p, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(j.X_child_jointC.R, Mat3::Identity());
  EXPECT_EQ(j.X_child_jointC.p, Vec3(0, -0.4, 0));
  ASSERT_EQ(j.coordinates.size(), 1u);
  const CoordinateSpec& q = j.coordinates[0];
  EXPECT_EQ(q.name, "q");
  EXPECT_EQ(q.unit, "rad");
  EXPECT_EQ(q.default_value, 0.25);
  EXPECT_EQ(*q.range_min, -1.0);
  EXPECT_EQ(*q.range_max, 2.0);
  EXPECT_TRUE(q.clamped);
  EXPECT_TRUE(q.locked);
  EXPECT_GT(q.at.line, 0);
  EXPECT_EQ(m.FindCoordinate("q")->motion, MotionType::kRotational);
  EXPECT_EQ(m.FindCoordinate("q")->joint, "pin");
}

struct FixedTypeCase {
  const char* osim;
  const char* kinefit;
  std::vector<Vec3> axes;
  std::vector<std::string> units;  // kinefit's coordinate order
};

TEST(OsimModel, EveryFixedJointTypeHasItsAxesAndUnits) {
  const FixedTypeCase cases[] = {
      {"WeldJoint", "weld", {}, {}},
      {"SliderJoint", "prismatic", {Vec3::UnitX()}, {"m"}},
      {"UniversalJoint", "universal", {Vec3::UnitX(), Vec3::UnitY()}, {"rad", "rad"}},
      {"GimbalJoint", "gimbal", {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()}, {"rad", "rad", "rad"}},
      {"BallJoint", "ball", {}, {"rad", "rad", "rad"}},
      {"PlanarJoint", "planar", {}, {"rad", "m", "m"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.osim);
    const OsimModel m = ParseOsim(Osim4(Chain(Joint(c.osim, "j", "/bodyset/a", "/bodyset/b"))), "m.osim");
    const JointSpec& j = JointNamed(m, "j");
    EXPECT_EQ(j.type, c.kinefit);
    EXPECT_EQ(j.axes, c.axes);
    std::vector<std::string> units;
    for (const auto& q : j.coordinates) units.push_back(q.unit);
    EXPECT_EQ(units, c.units);
    // Coordinates the file does not list get OpenSim's default names.
    if (!j.coordinates.empty()) EXPECT_EQ(j.coordinates[0].name, "j_coord_0");
  }
}

// OpenSim's FreeJoint lists rotations then translations; kinefit's free joint is
// translations then rotations. The CoordinateSet order (for .mot files) stays OpenSim's.
TEST(OsimModel, FreeJointCoordinatesAreReorderedForKinefitButNotForOutputs) {
  std::string coords;
  for (const char* n : {"rx", "ry", "rz", "tx", "ty", "tz"}) coords += Coordinate(n);
  const OsimModel m = ParseOsim(
      Osim4(Joint("FreeJoint", "root", "/ground", "/bodyset/a", "<coordinates>" + coords + "</coordinates>") +
            Joint("WeldJoint", "w1", "/bodyset/a", "/bodyset/b") + Joint("WeldJoint", "w2", "/bodyset/b", "/bodyset/c")),
      "m.osim");
  const JointSpec& root = JointNamed(m, "root");
  EXPECT_EQ(root.type, "free");
  EXPECT_EQ(root.parent, "ground");
  EXPECT_EQ(Names(root.coordinates), (std::vector<std::string>{"tx", "ty", "tz", "rx", "ry", "rz"}));
  EXPECT_EQ(root.coordinates[0].unit, "m");
  EXPECT_EQ(root.coordinates[3].unit, "rad");
  ASSERT_EQ(m.coordinates.size(), 6u);
  EXPECT_EQ(m.coordinates[0].name, "rx");
  EXPECT_EQ(m.coordinates[0].motion, MotionType::kRotational);
  EXPECT_EQ(m.coordinates[5].name, "tz");
  EXPECT_EQ(m.coordinates[5].motion, MotionType::kTranslational);
}

std::string Axis(const std::string& name, const std::string& coords, const std::string& axis,
                 const std::string& function) {
  return "<TransformAxis name=\"" + name + "\"><coordinates>" + coords + "</coordinates><axis>" + axis + "</axis>" +
         function + "</TransformAxis>\n";
}

// Every function kind, with and without the <function> wrapper, in a CustomJoint.
std::string CustomJointWithEveryFunction() {
  const std::string st =
      "<SpatialTransform>\n" +
      Axis("rotation1", "flex", "0 0 1",
           "<function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></function>") +
      Axis("rotation2", "flex", "1 0 0", "<PolynomialFunction name=\"function\"><coefficients>2 0 1</coefficients>"
                                         "</PolynomialFunction>") +
      Axis("rotation3", "", "0 1 0", "<Constant name=\"function\"><value>0.3</value></Constant>") +
      Axis("translation1", "slide", "1 0 0",
           "<function><LinearFunction><coefficients>-1 0</coefficients></LinearFunction></function>") +
      Axis("translation2", "flex", "0 1 0",
           "<function><PiecewiseLinearFunction><x>0 1</x><y>0 2</y></PiecewiseLinearFunction></function>") +
      Axis("translation3", "beta", "0 0 1",
           "<function><MultiplierFunction><function><NaturalCubicSpline><x>-1 0 0.5 2</x><y>0.1 -0.2 0.3 0"
           "</y></NaturalCubicSpline></function><scale>2</scale></MultiplierFunction></function>") +
      "</SpatialTransform>\n";
  // Listed in another order than their first use in the axes.
  return Joint("CustomJoint", "knee", "/bodyset/a", "/bodyset/b",
               "<coordinates>" + Coordinate("beta") + Coordinate("slide") + Coordinate("flex", "<range>-2 0.2</range>") +
                   "</coordinates>\n" + st);
}

TEST(OsimModel, CustomJointReadsEveryFunctionKind) {
  const OsimModel m = ParseOsim(Osim4(Chain(CustomJointWithEveryFunction())), "m.osim");
  const JointSpec& j = JointNamed(m, "knee");
  EXPECT_EQ(j.type, "custom");
  ASSERT_EQ(j.transform.size(), 6u);
  // OpenSim orders a custom joint's coordinates by first appearance in its axes.
  EXPECT_EQ(Names(j.coordinates), (std::vector<std::string>{"flex", "slide", "beta"}));
  EXPECT_EQ(*j.coordinates[0].range_max, 0.2);
  EXPECT_EQ(j.transform[0].axis, Vec3::UnitZ());
  EXPECT_EQ(j.transform[2].axis, Vec3::UnitY());
  EXPECT_TRUE(j.transform[2].coordinates.empty());
  const double x = 0.5;
  EXPECT_DOUBLE_EQ(j.transform[0].function->Evaluate(x), 0.5);
  EXPECT_DOUBLE_EQ(j.transform[1].function->Evaluate(x), 2 * x * x + 1);  // highest power first
  EXPECT_DOUBLE_EQ(j.transform[2].function->Evaluate(nullptr, nullptr), 0.3);
  EXPECT_DOUBLE_EQ(j.transform[3].function->Evaluate(0.25), -0.25);
  EXPECT_DOUBLE_EQ(j.transform[4].function->Evaluate(0.25), 0.5);
  EXPECT_EQ(j.transform[5].function->kind(), FunctionKind::kMultiplier);
  EXPECT_DOUBLE_EQ(j.transform[5].function->Evaluate(0.5), 2 * 0.3);  // through its knot, scaled
  EXPECT_DOUBLE_EQ(j.transform[5].function->Evaluate(-1.0), 2 * 0.1);
  // Motion types as OpenSim derives them: slope ±1 on a rotation axis → rotational
  // (flex; its polynomial and spline axes do not override), on a translation axis →
  // translational (slide), only nonlinear axes → coupled (beta; no unit of its own).
  EXPECT_EQ(m.FindCoordinate("flex")->motion, MotionType::kRotational);
  EXPECT_EQ(m.FindCoordinate("slide")->motion, MotionType::kTranslational);
  EXPECT_EQ(m.FindCoordinate("beta")->motion, MotionType::kCoupled);
  EXPECT_EQ(j.coordinates[0].unit, "rad");
  EXPECT_EQ(j.coordinates[1].unit, "m");
  EXPECT_EQ(j.coordinates[2].unit, "");
}

TEST(OsimModel, CouplersMarkersAndGravity) {
  const std::string coupler =
      "<CoordinateCouplerConstraint name=\"pat\"><isEnforced>true</isEnforced>"
      "<coupled_coordinates_function><SimmSpline><x>0 1 2</x><y>0 0.5 3</y></SimmSpline>"
      "</coupled_coordinates_function><independent_coordinate_names>q</independent_coordinate_names>"
      "<dependent_coordinate_name>p</dependent_coordinate_name><scale_factor>2</scale_factor>"
      "</CoordinateCouplerConstraint>\n"
      "<PointOnLineConstraint name=\"off\"><isEnforced>false</isEnforced></PointOnLineConstraint>\n";
  const std::string markers =
      "<Marker name=\"m1\"><socket_parent_frame>/bodyset/b</socket_parent_frame><location>1 2 3</location>"
      "<fixed>true</fixed></Marker>\n"
      "<Marker name=\"m2\"><socket_parent_frame>/jointset/pin/b_offset</socket_parent_frame>"
      "<location>0 0 1</location></Marker>\n"
      "<Marker name=\"m3\"><socket_parent_frame>/ground</socket_parent_frame><location>0 0 1</location></Marker>\n"
      // A relative path that does not resolve from the marker: OpenSim falls back to the
      // one component of that name.
      "<Marker name=\"m4\"><socket_parent_frame>../bodyset/c</socket_parent_frame><location>0 0 2</location>"
      "</Marker>\n";
  const std::string pin = Joint("PinJoint", "pin", "/bodyset/a", "b_offset",
                                "<coordinates>" + Coordinate("q") + "</coordinates><frames>"
                                "<PhysicalOffsetFrame name=\"b_offset\"><socket_parent>/bodyset/b</socket_parent>"
                                "<translation>0 1 0</translation><orientation>1.5707963267948966 0 0</orientation>"
                                "</PhysicalOffsetFrame></frames>");
  const OsimModel m = ParseOsim(Osim4(Chain(pin), coupler, markers, "0 0 -9.81"), "m.osim");
  EXPECT_LT((m.up - Vec3::UnitZ()).norm(), 1e-15);
  ASSERT_EQ(m.spec.couplers.size(), 1u);
  const CouplerSpec& c = m.spec.couplers[0];
  EXPECT_EQ(c.name, "pat");
  EXPECT_EQ(c.dependent, "p");
  EXPECT_EQ(c.independent, std::vector<std::string>{"q"});
  EXPECT_DOUBLE_EQ(c.function.Evaluate(1.0), 2 * 0.5);  // scale_factor · f
  ASSERT_EQ(m.spec.sensors.size(), 3u);
  EXPECT_EQ(m.spec.sensors[2].segment, "c");
  EXPECT_EQ(m.spec.sensors[2].X_segment_sensor.p, Vec3(0, 0, 2));
  EXPECT_EQ(m.spec.sensors[0].kind, "position");
  EXPECT_EQ(m.spec.sensors[0].segment, "b");
  EXPECT_EQ(m.spec.sensors[0].X_segment_sensor.p, Vec3(1, 2, 3));
  EXPECT_EQ(m.marker_fixed, (std::vector<bool>{true, false, false}));
  // On the offset frame: (0, 1, 0) + Rx(90°)·(0, 0, 1) = (0, 0, 0).
  EXPECT_EQ(m.spec.sensors[1].segment, "b");
  EXPECT_LT((m.spec.sensors[1].X_segment_sensor.p - Vec3(0, 0, 0)).norm(), 1e-15);
  // Every offset frame, resolved to its body; ".." in a socket is the frame's owner.
  ASSERT_EQ(m.frames.size(), 2u);
  EXPECT_EQ(m.frames[0].path, "/bodyset/c/c_imu");  // file order: bodies before joints
  EXPECT_EQ(m.FindFrame("c_imu")->body, "c");
  EXPECT_EQ(m.FindFrame("c_imu")->X_body_frame.p, Vec3(0, 0, 0.5));
  EXPECT_EQ(m.frames[1].path, "/jointset/pin/b_offset");
  EXPECT_EQ(m.FindFrame("b_offset")->body, "b");
  EXPECT_EQ(m.FindFrame("b_offset")->X_body_frame.p, Vec3(0, 1, 0));
  // One line for the muscles, one for the disabled constraint, one for the ground marker.
  ASSERT_EQ(m.warnings.size(), 3u);
  EXPECT_NE(m.warnings[0].find("ForceSet (1)"), std::string::npos);
  EXPECT_NE(m.warnings[1].find("PointOnLineConstraint 'off'"), std::string::npos);
  EXPECT_NE(m.warnings[2].find("m3"), std::string::npos);
}

// The same chain in the older layout: each joint inside its child body, frames as
// location_in_parent/orientation_in_parent and location/orientation, a CoordinateSet,
// bare functions; it must give the 4.x spec.
TEST(OsimModel, OlderLayoutGivesTheSameSpecAsFormat4) {
  const std::string old_doc = R"(<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="20303">
<Model name="m">
<gravity> 0 -9.80665 0</gravity>
<BodySet><objects>
<Body name="ground"><Joint/></Body>
<Body name="a"><Joint><CustomJoint name="root">
  <parent_body>ground</parent_body>
  <location_in_parent>0 1 0</location_in_parent><orientation_in_parent>0 0 0.5</orientation_in_parent>
  <location>0 0 0</location><orientation>0 0 0</orientation>
  <CoordinateSet><objects>
    <Coordinate name="tilt"><motion_type>rotational</motion_type><default_value>0.1</default_value>
      <range>-1 1</range><clamped>false</clamped><locked>false</locked></Coordinate>
  </objects></CoordinateSet>
  <SpatialTransform>
    <TransformAxis name="rotation1"><coordinates>tilt</coordinates><axis>0 0 1</axis>
      <function><LinearFunction><coefficients> 1 0</coefficients></LinearFunction></function></TransformAxis>
    <TransformAxis name="rotation2"><coordinates></coordinates><axis>0 1 0</axis>
      <Constant><value>0</value></Constant></TransformAxis>
    <TransformAxis name="rotation3"><coordinates></coordinates><axis>1 0 0</axis>
      <Constant><value>0</value></Constant></TransformAxis>
    <TransformAxis name="translation1"><coordinates>tilt</coordinates><axis>1 0 0</axis>
      <SimmSpline><x>-1 0 1</x><y>0 0.1 0.4</y></SimmSpline></TransformAxis>
    <TransformAxis name="translation2"><coordinates></coordinates><axis>0 1 0</axis>
      <Constant><value>0</value></Constant></TransformAxis>
    <TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis>
      <Constant><value>0</value></Constant></TransformAxis>
  </SpatialTransform>
</CustomJoint></Joint></Body>
<Body name="b"><Joint><PinJoint name="pin">
  <parent_body>a</parent_body>
  <location_in_parent>0.1 0.2 0.3</location_in_parent><orientation_in_parent>0.3 -0.2 0.1</orientation_in_parent>
  <location>0 -0.4 0</location><orientation>0 0 0.2</orientation>
  <CoordinateSet><objects><Coordinate name="q"/></objects></CoordinateSet>
</PinJoint></Joint></Body>
</objects></BodySet>
<MarkerSet><objects>
<Marker name="m1"><body>b</body><location> 1 2 3</location><fixed>false</fixed></Marker>
</objects></MarkerSet>
</Model>
</OpenSimDocument>
)";
  const OsimModel m = ParseOsim(old_doc, "old.osim");
  EXPECT_EQ(m.version, 20303);
  ASSERT_EQ(m.spec.segments.size(), 2u);  // ground is not a segment
  ASSERT_EQ(m.spec.joints.size(), 2u);
  const JointSpec& root = JointNamed(m, "root");
  EXPECT_EQ(root.parent, "ground");
  EXPECT_EQ(root.child, "a");
  EXPECT_LT((root.X_parent_jointP.R - Xyz(0, 0, 0.5)).norm(), 1e-15);
  EXPECT_EQ(root.X_parent_jointP.p, Vec3(0, 1, 0));
  EXPECT_EQ(root.coordinates[0].name, "tilt");
  EXPECT_EQ(root.coordinates[0].default_value, 0.1);
  EXPECT_DOUBLE_EQ(root.transform[3].function->Evaluate(1.0), 0.4);
  EXPECT_EQ(root.transform[1].function->kind(), FunctionKind::kConstant);
  const JointSpec& pin = JointNamed(m, "pin");
  EXPECT_EQ(pin.parent, "a");
  EXPECT_LT((pin.X_parent_jointP.R - Xyz(0.3, -0.2, 0.1)).norm(), 1e-15);
  EXPECT_EQ(pin.X_parent_jointP.p, Vec3(0.1, 0.2, 0.3));
  EXPECT_LT((pin.X_child_jointC.R - Xyz(0, 0, 0.2)).norm(), 1e-15);
  EXPECT_EQ(pin.X_child_jointC.p, Vec3(0, -0.4, 0));
  ASSERT_EQ(m.spec.sensors.size(), 1u);
  EXPECT_EQ(m.spec.sensors[0].segment, "b");
  EXPECT_EQ(m.spec.sensors[0].X_segment_sensor.p, Vec3(1, 2, 3));
}

// Format versions 30501–30515 named a joint's frames through <connectors>, and placed them
// with location_in_parent / location_in_child.
TEST(OsimModel, ConnectorLayoutOfEarly4xFiles) {
  const std::string joints = Joint("FreeJoint", "root", "/ground", "/bodyset/a") +
                             R"(<PinJoint name="pin">
<connectors>
<Connector_PhysicalFrame_ name="parent_frame"><connectee_name>a</connectee_name></Connector_PhysicalFrame_>
<Connector_PhysicalFrame_ name="child_frame"><connectee_name>b</connectee_name></Connector_PhysicalFrame_>
</connectors>
<location_in_parent>0 0.5 0</location_in_parent><orientation_in_parent>0 0 0</orientation_in_parent>
<location_in_child>0.1 0 0</location_in_child><orientation_in_child>0 0.4 0</orientation_in_child>
</PinJoint>
)" + Joint("WeldJoint", "weld", "/bodyset/b", "/bodyset/c");
  const OsimModel m = ParseOsim(Osim4(joints), "c.osim");
  const JointSpec& pin = JointNamed(m, "pin");
  EXPECT_EQ(pin.parent, "a");
  EXPECT_EQ(pin.child, "b");
  EXPECT_EQ(pin.X_parent_jointP.p, Vec3(0, 0.5, 0));
  EXPECT_EQ(pin.X_child_jointC.p, Vec3(0.1, 0, 0));
  EXPECT_LT((pin.X_child_jointC.R - Xyz(0, 0.4, 0)).norm(), 1e-15);
}

int LineOf(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

TEST(OsimModel, UnsupportedJointConstraintAndFunctionNameTheElementAndLine) {
  const std::string ellipsoid = Osim4(Chain(Joint("EllipsoidJoint", "scap", "/bodyset/a", "/bodyset/b")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(ellipsoid, "e.osim"); },
                               {"e.osim:" + std::to_string(LineOf(ellipsoid, "<EllipsoidJoint")) + ":",
                                "EllipsoidJoint", "'scap'", "not supported"}));
  const std::string constraint =
      Osim4(Chain(Joint("PinJoint", "pin", "/bodyset/a", "/bodyset/b")),
            "<ConstantDistanceConstraint name=\"cd\"><isEnforced>true</isEnforced></ConstantDistanceConstraint>\n");
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(constraint, "c.osim"); },
                               {"c.osim:" + std::to_string(LineOf(constraint, "<ConstantDistanceConstraint")) + ":",
                                "ConstantDistanceConstraint", "not supported"}));
  const std::string gcv = Osim4(Chain(Joint(
      "CustomJoint", "cj", "/bodyset/a", "/bodyset/b",
      "<SpatialTransform>\n" +
          Axis("rotation1", "q", "0 0 1", "<GCVSpline name=\"function\"><x>0 1</x><y>0 1</y></GCVSpline>") +
          "</SpatialTransform>\n")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(gcv, "g.osim"); },
                               {"g.osim:" + std::to_string(LineOf(gcv, "<GCVSpline")) + ":", "GCVSpline",
                                "not supported"}));
  const std::string bad_spline = Osim4(Chain(Joint(
      "CustomJoint", "cj", "/bodyset/a", "/bodyset/b",
      "<SpatialTransform>\n" +
          Axis("rotation1", "q", "0 0 1", "<SimmSpline><x>0 1 0.5</x><y>0 1 2</y></SimmSpline>") +
          "</SpatialTransform>\n")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(bad_spline, "s.osim"); },
                               {"s.osim:" + std::to_string(LineOf(bad_spline, "<SimmSpline")) + ":", "SimmSpline"}));
}

TEST(OsimModel, CouplerArgumentsMustMatchItsFunction) {
  const std::string two = Osim4(
      Chain(Joint("PinJoint", "pin", "/bodyset/a", "/bodyset/b")),
      "<CoordinateCouplerConstraint name=\"c2\"><coupled_coordinates_function><LinearFunction><coefficients>1 0"
      "</coefficients></LinearFunction></coupled_coordinates_function>"
      "<independent_coordinate_names>q r</independent_coordinate_names>"
      "<dependent_coordinate_name>p</dependent_coordinate_name></CoordinateCouplerConstraint>\n");
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(two, "c.osim"); },
                               {"c.osim:" + std::to_string(LineOf(two, "<LinearFunction")) + ":", "'c2'",
                                "2 independent", "takes 1"}));
}

TEST(OsimModel, MalformedInputsGiveFileAndLine) {
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseOsim("<OpenSimDocument Version=\"40000\">\n<Model>\n<BodySet>\n</Model>\n", "bad.osim"); },
      {"bad.osim:4:", "malformed XML"}));
  const std::string unknown_frame = Osim4(Chain(Joint("PinJoint", "pin", "/bodyset/a", "/bodyset/bb")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(unknown_frame, "f.osim"); },
                               {"f.osim:" + std::to_string(LineOf(unknown_frame, "/bodyset/bb")) + ":",
                                "'/bodyset/bb' does not exist", "/bodyset/b"}));
  const std::string not_a_number = Osim4(Chain(Joint(
      "PinJoint", "pin", "/bodyset/a", "/bodyset/b",
      "<coordinates>" + Coordinate("q", "<range>-1 x</range>") + "</coordinates>")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(not_a_number, "n.osim"); },
                               {"n.osim:" + std::to_string(LineOf(not_a_number, "<range>")) + ":", "'x'",
                                "not a finite number"}));
  const std::string reversed = Osim4(Chain(Joint("PinJoint", "pin", "/bodyset/a", "/bodyset/b",
                                                 "<reverse>true</reverse>")));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(reversed, "r.osim"); }, {"r.osim:", "reversed"}));
  const std::string ground_child = Osim4(Joint("PinJoint", "pin", "/bodyset/a", "/ground"));
  EXPECT_TRUE(ThrowsInputError([&] { ParseOsim(ground_child, "g.osim"); }, {"g.osim:", "ground as its child"}));
  EXPECT_TRUE(ThrowsInputError([] { ReadOsim("/nonexistent/model.osim"); }, {"/nonexistent/model.osim"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseOsim("<OpenSimDocument Version=\"40000\"><IKTool/></OpenSimDocument>", "t.osim"); },
                               {"t.osim:1:", "not an OpenSim model"}));
}

}  // namespace
}  // namespace kinefit::opensim
