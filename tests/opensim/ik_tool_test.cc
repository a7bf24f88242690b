// OpenSim's IK tool on kinefit's solver, against OpenSim's own result on the real gait2354
// walk (subject01_Setup_IK.xml): kinefit's objective at every frame is at most OpenSim's
// at OpenSim's solution, the coordinates agree, and the marker errors are OpenSim's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/io/sto.h"
#include "kinefit/io/trc.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/units.h"
#include "kinefit/opensim/ik_outputs.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

// A State from one row of OpenSim coordinates (SI, CoordinateSet order), by name.
State StateFromOsimRow(const IkProblem& p, const Eigen::RowVectorXd& q_si) {
  State s = State::Reference(p.model);
  for (std::size_t c = 0; c < p.osim.coordinates.size(); ++c) {
    const int mc = p.model.FindCoordinate(p.osim.coordinates[c].name);
    s.q[p.model.coordinates()[static_cast<std::size_t>(mc)].q_index] = q_si[static_cast<Eigen::Index>(c)];
  }
  EnforceCouplers(p.model, s);
  return s;
}

// Unweighted marker RMS of one frame, as OpenSim's error file reports it.
double MarkerRms(const IkProblem& p, std::size_t frame, const State& state) {
  KinematicsData kd(p.model);
  CalcForwardKinematics(p.model, state, kd);
  double sum = 0.0;
  int n = 0;
  for (std::size_t s = 0; s < p.model.sensors().size(); ++s) {
    if (!p.data.at(frame, s).valid()) continue;
    sum += (SensorPose(p.model, kd, static_cast<int>(s)).p - p.data.at(frame, s).p_world).squaredNorm();
    ++n;
  }
  return std::sqrt(sum / n);
}

struct Comparison {
  double worst_objective_excess = -1e300;  // max over frames of kinefit − OpenSim
  double mean_marker_rms_m = 0.0, opensim_marker_rms_m = 0.0;
  std::vector<double> rms_deg;             // per OpenSim coordinate, rotational only (NaN otherwise)
  std::vector<std::string> names;
};

Comparison CompareWithOpenSim(const std::string& dir, const ToolOverrides& overrides = {}) {
  const IkSetup setup = ReadIkSetup(SharedData(dir + "/subject01_Setup_IK.xml").string());
  const IkProblem p = BuildIkProblem(setup, overrides);
  const IkToolResult r = SolveIkProblem(p);
  const Eigen::MatrixXd ours = OsimCoordinateValues(p, r);
  const io::NumericTable mot = io::ReadSto(SharedData(dir + "/subject01_walk1_ik.mot"));
  const Eigen::MatrixXd all_theirs = MotionToSi(mot, p.osim.coordinates, "mot");
  // OpenSim's rows at kinefit's frame times (gait2392's .mot runs past the TRC's end).
  Eigen::MatrixXd theirs(ours.rows(), ours.cols());
  for (Eigen::Index f = 0; f < ours.rows(); ++f) {
    const auto it = std::find_if(mot.time_s.begin(), mot.time_s.end(),
                                 [&](double t) { return std::abs(t - p.data.time_s[static_cast<std::size_t>(f)]) < 1e-6; });
    EXPECT_NE(it, mot.time_s.end()) << "no OpenSim row at t = " << p.data.time_s[static_cast<std::size_t>(f)];
    theirs.row(f) = it == mot.time_s.end() ? ours.row(f) : all_theirs.row(it - mot.time_s.begin());
  }
  EXPECT_EQ(r.not_converged, 0);
  Comparison c;
  KinematicsData kd(p.model);
  for (Eigen::Index f = 0; f < ours.rows(); ++f) {
    const double at_opensim = OpenSimObjective(p, static_cast<std::size_t>(f), StateFromOsimRow(p, theirs.row(f)), kd);
    c.worst_objective_excess = std::max(c.worst_objective_excess, r.objective[static_cast<std::size_t>(f)] - at_opensim);
  }
  const Eigen::MatrixXd diff = ours - theirs;
  for (std::size_t k = 0; k < p.osim.coordinates.size(); ++k) {
    c.names.push_back(p.osim.coordinates[k].name);
    const bool rot = p.osim.coordinates[k].motion == MotionType::kRotational;
    c.rms_deg.push_back(rot ? std::sqrt(diff.col(static_cast<Eigen::Index>(k)).squaredNorm() / diff.rows()) * kDegPerRad : NAN);
  }
  for (Eigen::Index f = 0; f < theirs.rows(); ++f) {
    c.mean_marker_rms_m += MarkerRms(p, static_cast<std::size_t>(f), r.states[static_cast<std::size_t>(f)]) / theirs.rows();
    c.opensim_marker_rms_m += MarkerRms(p, static_cast<std::size_t>(f), StateFromOsimRow(p, theirs.row(f))) / theirs.rows();
  }
  return c;
}

TEST(IkTool, Gait2354WalkReachesOpenSimsOptimumOrBetter) {
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354"));
  const Comparison c = CompareWithOpenSim("gait/opensim-gait2354");
  // OpenSim stops at accuracy 1e-5; kinefit converges further: never worse than OpenSim's
  // objective (≈ 0.0125 m² per frame) by more than rounding of the .mot's 8 decimals.
  EXPECT_LE(c.worst_objective_excess, 1e-9);
  for (std::size_t k = 0; k < c.names.size(); ++k) {
    if (!std::isnan(c.rms_deg[k])) EXPECT_LT(c.rms_deg[k], 0.5) << c.names[k];
    std::printf("%-20s %.4f deg RMS\n", c.names[k].c_str(), c.rms_deg[k]);
  }
  EXPECT_NEAR(c.mean_marker_rms_m, 0.0219, 0.0002);  // MANIFEST: 21.9 mm per frame
  std::printf("worst objective excess %.3g m^2, marker RMS %.2f mm (OpenSim %.2f mm)\n", c.worst_objective_excess,
              1e3 * c.mean_marker_rms_m, 1e3 * c.opensim_marker_rms_m);
}

// The shared gait2392 .mot is not this trial's optimum (it runs to 4.0 s while the TRC
// ends at 2.5 s, and at the common times its marker RMS is 26.6 mm against kinefit's
// 22.1 mm): only "never worse than OpenSim's coordinates" can be checked on it.
TEST(IkTool, Gait2392WalkIsNeverWorseThanOpenSimsCoordinates) {
  KINEFIT_REQUIRE_SHARED(SharedData("opensim/gait2392"));
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354/subject01_walk1.trc"));
  ToolOverrides o;  // MANIFEST: the same TRC as gait2354's, which the 2392 folder lacks
  o.data_file = SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  const Comparison c = CompareWithOpenSim("opensim/gait2392", o);
  EXPECT_LE(c.worst_objective_excess, 0.0);
  EXPECT_LT(c.mean_marker_rms_m, c.opensim_marker_rms_m);
  std::printf("worst objective excess %.3g m^2, marker RMS %.2f mm (OpenSim %.2f mm)\n", c.worst_objective_excess,
              1e3 * c.mean_marker_rms_m, 1e3 * c.opensim_marker_rms_m);
}

TEST(IkTool, MissingModelFileNamesTheSetupsElementAndLine) {
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354"));
  IkSetup setup = ReadIkSetup(SharedData("gait/opensim-gait2354/subject01_Setup_IK.xml").string());
  setup.model_file = setup.model_file.parent_path() / "no_such_model.osim";
  try {
    BuildIkProblem(setup, {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("subject01_Setup_IK.xml:5: <model_file>"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no_such_model.osim"), std::string::npos) << e.what();
  }
}

// constraint_weight < ∞ is not modelled (couplers stay exact): on a model with couplers
// the problem says so, naming the setup's line; without couplers (gait2354's setup gives
// 20) or at Inf there is nothing to say.
TEST(IkTool, FiniteConstraintWeightOnCoupledModelIsReported) {
  const auto osim = SharedData("opensim/models/leg6dof9musc.osim");
  KINEFIT_REQUIRE_SHARED(osim);
  const OsimModel om = ReadOsim(osim.string());
  const Model m = BuildModel(om.spec);
  ASSERT_EQ(m.couplers().size(), 1u);
  // Two frames of its markers at the default posture.
  KinematicsData kd(m);
  CalcForwardKinematics(m, State::Reference(m), kd);
  io::MarkerTable trc;
  trc.data_rate_hz = trc.camera_rate_hz = trc.orig_data_rate_hz = 100.0;
  trc.units = "m";
  trc.frame_numbers = {1, 2};
  trc.time_s = {0.0, 0.01};
  trc.xyz_m.resize(2, 3 * static_cast<Eigen::Index>(m.sensors().size()));
  IkSetup setup;
  for (std::size_t s = 0; s < m.sensors().size(); ++s) {
    trc.marker_names.push_back(m.sensors()[s].name);
    for (int f = 0; f < 2; ++f) trc.xyz_m.row(f).segment<3>(3 * static_cast<Eigen::Index>(s)) = SensorPose(m, kd, static_cast<int>(s)).p.transpose();
    setup.marker_tasks.push_back({m.sensors()[s].name, true, 1.0, 0});
  }
  const auto dir = kinefit::testing::ScratchDir();
  io::WriteTrc(dir / "still.trc", trc);
  setup.file = (dir / "setup.xml").string();
  setup.model_file = osim;
  setup.marker_file = dir / "still.trc";
  setup.constraint_weight = 20.0;
  setup.lines["constraint_weight"] = 7;
  auto has_note = [](const IkProblem& p) {
    return std::any_of(p.warnings.begin(), p.warnings.end(), [](const std::string& w) {
      return w.find("setup.xml:7: <constraint_weight> 20") != std::string::npos && w.find("coordinate couplers (1) exactly") != std::string::npos;
    });
  };
  EXPECT_TRUE(has_note(BuildIkProblem(setup, {})));
  setup.constraint_weight = INFINITY;
  EXPECT_FALSE(has_note(BuildIkProblem(setup, {})));
  const auto gait = SharedData("gait/opensim-gait2354/subject01_Setup_IK.xml");
  KINEFIT_REQUIRE_SHARED(gait);
  const IkProblem g = BuildIkProblem(ReadIkSetup(gait.string()), {});
  for (const std::string& w : g.warnings) EXPECT_EQ(w.find("constraint_weight"), std::string::npos) << w;
}

}  // namespace
}  // namespace kinefit::opensim
