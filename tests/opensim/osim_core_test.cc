// The imported OpenSim models through kinefit's own core: every shared model builds, the
// core's forward kinematics at OpenSim's IK solution puts the gait2354 markers where
// OpenSim put them, and consistent virtual data on gait2354 are recovered exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "kinefit/ik/lm_solver.h"
#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/units.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

// A State from one row of OpenSim coordinates (SI), by name.
State StateFromOsimRow(const Model& m, const OsimModel& om, const Eigen::RowVectorXd& q_si) {
  State s = State::Reference(m);
  for (std::size_t c = 0; c < om.coordinates.size(); ++c) {
    const int mc = m.FindCoordinate(om.coordinates[c].name);
    EXPECT_GE(mc, 0) << om.coordinates[c].name;
    const Coordinate& coord = m.coordinates()[static_cast<std::size_t>(mc)];
    EXPECT_FALSE(coord.derived) << "gait models have no ball joints";
    s.q[coord.q_index] = q_si[static_cast<Eigen::Index>(c)];
  }
  EnforceCouplers(m, s);
  return s;
}

TEST(OsimCore, EverySharedModelBuilds) {
  KINEFIT_REQUIRE_SHARED(SharedData("opensim/models"));
  for (const char* f : {"opensim/models/Rajagopal2016.osim", "opensim/models/arm26.osim", "opensim/models/arm26_v30000.osim",
                        "opensim/models/double_pendulum.osim", "opensim/models/gait2354_simbody.osim",
                        "opensim/models/leg6dof9musc.osim", "opensim/models/leg6dof9musc_v20303.osim",
                        "gait/opensim-gait2354/subject01_simbody.osim", "opensim/gait2392/subject01_simbody.osim"}) {
    const OsimModel om = ReadOsim(SharedData(f).string());
    const Model m = BuildModel(om.spec);
    EXPECT_EQ(m.segments().size(), om.spec.segments.size()) << f;
    EXPECT_EQ(m.coordinates().size(), om.coordinates.size()) << f;
    const State s = State::Reference(m);
    KinematicsData d(m);
    CalcForwardKinematics(m, s, d);
    for (const Pose& X : d.X_world_segment) EXPECT_TRUE(X.p.allFinite() && X.R.allFinite()) << f;
  }
}

TEST(OsimCore, Gait2354MarkersAtOpenSimsSolutionAreAtOpenSimsDistances) {
  const auto dir = SharedData("gait/opensim-gait2354");
  KINEFIT_REQUIRE_SHARED(dir);
  const OsimModel om = ReadOsim((dir / "subject01_simbody.osim").string());
  const Model m = BuildModel(om.spec);
  const io::NumericTable mot = io::ReadSto(dir / "subject01_walk1_ik.mot");
  const io::MarkerTable trc = io::ReadTrc(dir / "subject01_walk1.trc");
  const IkSetup setup = ReadIkSetup((dir / "subject01_Setup_IK.xml").string());
  const Eigen::MatrixXd q_si = MotionToSi(mot, om.coordinates, "subject01_walk1_ik.mot");
  std::vector<std::pair<int, int>> markers;  // model sensor, TRC column
  for (const auto& task : setup.marker_tasks) {
    if (!task.apply || task.weight <= 0) continue;
    const int s = m.FindSensor(task.name), c = trc.MarkerIndex(task.name);
    if (s >= 0 && c >= 0) markers.emplace_back(s, c);
  }
  ASSERT_EQ(markers.size(), 31u);
  KinematicsData d(m);
  double sum_rms = 0;
  for (Eigen::Index r = 0; r < q_si.rows(); ++r) {
    CalcForwardKinematics(m, StateFromOsimRow(m, om, q_si.row(r)), d);
    const auto frame = static_cast<Eigen::Index>(std::lround(mot.time_s[static_cast<std::size_t>(r)] * trc.data_rate_hz));
    double sum_sq = 0;
    for (const auto& [s, c] : markers) {
      sum_sq += (SensorPose(m, d, s).p - trc.xyz_m.row(frame).segment<3>(3 * c).transpose()).squaredNorm();
    }
    sum_rms += std::sqrt(sum_sq / static_cast<double>(markers.size()));
  }
  EXPECT_NEAR(sum_rms / static_cast<double>(q_si.rows()), 0.0219, 0.0002);  // MANIFEST: 21.9 mm
}

TEST(OsimCore, Gait2354ConsistentVirtualDataAreRecoveredExactly) {
  const auto dir = SharedData("gait/opensim-gait2354");
  KINEFIT_REQUIRE_SHARED(dir);
  const OsimModel om = ReadOsim((dir / "subject01_simbody.osim").string());
  const Model m = BuildModel(om.spec);
  const Eigen::MatrixXd q_si = MotionToSi(io::ReadSto(dir / "subject01_walk1_ik.mot"), om.coordinates, "walk");
  LmOptions o;
  o.step_tolerance = 1e-12;
  o.predicted_tolerance = 0.0;
  LmSolver solver(m, o);
  State state = StateFromOsimRow(m, om, q_si.row(0));
  std::vector<Pose> X(m.segments().size());
  KinematicsData d(m);
  std::vector<Sample> samples(m.sensors().size());
  double worst_rad = 0, worst_m = 0;
  for (Eigen::Index r = 0; r < q_si.rows(); r += 5) {
    const State truth = StateFromOsimRow(m, om, q_si.row(r));
    CalcForwardKinematics(m, truth, d);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i].p_world = SensorPose(m, d, static_cast<int>(i)).p;
    solver.Solve({0.01 * static_cast<double>(r), samples}, state, X);
    for (const Coordinate& c : m.coordinates()) {
      if (c.locked) continue;  // held at the default; OpenSim's file has them at that value too
      const double e = std::abs(state.q[c.q_index] - truth.q[c.q_index]);
      (c.unit == CoordinateUnit::kRadian ? worst_rad : worst_m) = std::max(c.unit == CoordinateUnit::kRadian ? worst_rad : worst_m, e);
    }
  }
  EXPECT_LT(worst_rad * kDegPerRad, 1e-6);  // issue 12: within 1e-6°
  EXPECT_LT(worst_m, 1e-9);                 // and 1e-9 m
}

}  // namespace
}  // namespace kinefit::opensim
