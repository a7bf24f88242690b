// Gait cycles on real walks (motion/gait_events.h, io::FeetOnPlates): OpenSim's
// walking2.c3d, whose force plates give the true foot contacts, and the gait2354 walk,
// whose heel markers' lowest points give the true strikes. Neither file has events
// (walking2's EVENT:USED is 0), so the cycles are detected.
#include <gtest/gtest.h>

#include "kinefit/io/c3d.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/io/opensim_export.h"
#include "kinefit/motion/gait_events.h"
#include "realdata_util.h"

namespace kinefit {
namespace {

using testing::SharedData;

std::vector<double> Times(const std::vector<TrialEvent>& events, const std::string& context, const std::string& label) {
  std::vector<double> out;
  for (const TrialEvent& e : events) {
    if (e.context == context && e.label == label) out.push_back(e.time_s);
  }
  return out;
}

// Onsets (up) or ends (down) of a plate's contact: |Fz| crossing 10 % of its peak.
std::vector<double> Contacts(const io::C3dFile& f, const io::ForcePlate& plate, bool onsets) {
  const io::PlateWrenches w = io::ComputeWrenches(f, plate);
  const std::vector<double> t = io::AnalogTimes(f);
  const Eigen::Vector3d n = plate.R_lab_plate.col(2);
  double peak = 0.0;
  for (Eigen::Index i = 0; i < w.force_N.rows(); ++i) peak = std::max(peak, std::abs(w.force_N.row(i).dot(n)));
  std::vector<double> out;
  bool on = false;
  for (Eigen::Index i = 0; i < w.force_N.rows(); ++i) {
    const bool now = std::abs(w.force_N.row(i).dot(n)) > 0.1 * peak;
    if (now != on && now == onsets) out.push_back(t[static_cast<std::size_t>(i)]);
    on = now;
  }
  return out;
}

TEST(RealGaitCycles, Walking2FeetOnItsPlatesAndItsDetectedEvents) {
  const auto path = SharedData("c3d/opensim/walking2.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const io::C3dFile f = io::ReadC3d(path);
  ASSERT_TRUE(f.events.empty());
  const std::vector<io::ForcePlate> plates = io::ReadForcePlates(f);
  ASSERT_EQ(plates.size(), 2u);
  const io::PlateFeet feet = io::FeetOnPlates(f, plates);
  SCOPED_TRACE(::testing::PrintToString(feet.notes));
  EXPECT_EQ(feet.body, (std::vector<std::string>{"calcn_r", "calcn_l"}));

  // Zeni on the lab's markers: calcaneus and second metatarsal, the pelvis as the mean of
  // its four markers (missing in part of the trial: NaN).
  GaitTracks tracks;
  const Measurements m = MeasurementsFromC3d(f);
  auto point = [&](const std::string& label, std::size_t frame) {
    const Sample& s = m.at(frame, static_cast<std::size_t>(m.FindSensor(label)));
    return s.valid() ? s.p_world : Vec3::Constant(NAN);
  };
  for (std::size_t k = 0; k < m.num_frames(); ++k) {
    tracks.time_s.push_back(m.time_s[k]);
    tracks.pelvis.push_back((point("LASI", k) + point("RASI", k) + point("LPSI", k) + point("RPSI", k)) / 4.0);
    tracks.heel[0].push_back(point("LCAL", k));
    tracks.toe[0].push_back(point("LMT2", k));
    tracks.heel[1].push_back(point("RCAL", k));
    tracks.toe[1].push_back(point("RMT2", k));
  }
  const std::vector<TrialEvent> events = DetectGaitEvents(tracks);
  // The markers cover about 2.1-3.3 s: two left strikes (one whole left cycle), one right.
  const auto left = GaitCyclesFromEvents(events, GaitSide::kLeft, m.time_s.front(), m.time_s.back());
  const auto right = GaitCyclesFromEvents(events, GaitSide::kRight, m.time_s.front(), m.time_s.back());
  ASSERT_EQ(left.size(), 1u);
  EXPECT_TRUE(right.empty());
  EXPECT_NEAR(left[0].stride_s(), 0.96, 0.05);
  // Against the plates: the right strike onto plate 1 and the left foot off plate 2.
  // Zeni's events lead or lag the force by a few frames (his paper: about 20 ms); here
  // the right strike comes 38 ms early.
  const std::vector<double> right_strikes = Times(events, "Right", "Foot Strike");
  ASSERT_EQ(right_strikes.size(), 1u);
  const std::vector<double> plate1_on = Contacts(f, plates[0], true), plate2_off = Contacts(f, plates[1], false);
  ASSERT_EQ(plate1_on.size(), 1u);
  EXPECT_NEAR(right_strikes[0], plate1_on[0], 0.05);
  ASSERT_FALSE(plate2_off.empty());
  EXPECT_NEAR(left[0].foot_off_s, plate2_off.back(), 0.05);
}

TEST(RealGaitCycles, Gait2354WalkFromTheTrackedModel) {
  KINEFIT_REQUIRE_SHARED(SharedData("gait/opensim-gait2354/subject01_walk1.trc"));
  const SensorMap map = LoadSensorMap("gait2354");
  const Measurements walk = testing::Mapped("gait/opensim-gait2354/subject01_walk1.trc", map);
  const Model model = ModelWithMapSensors(LoadModel("lower-limb"), map, walk);
  const TrackingResult r = Track(model, walk, {});
  GaitTracks tracks;
  std::string why;
  ASSERT_TRUE(GaitTracksFromModel(model, r.time_s, r.X_world_segment, &tracks, &why)) << why;
  const std::vector<TrialEvent> events = DetectGaitEvents(tracks);
  // 2.5 s at 60 Hz: right strikes at 0.6 and 1.83 s, left at 1.22 s (its next one, at
  // 2.45 s, is not a whole swing before the end): one right cycle, no left one.
  const auto right = GaitCyclesFromEvents(events, GaitSide::kRight, r.time_s.front(), r.time_s.back());
  EXPECT_TRUE(GaitCyclesFromEvents(events, GaitSide::kLeft, r.time_s.front(), r.time_s.back()).empty());
  ASSERT_EQ(right.size(), 1u);
  // The heel marker's lowest points (the heel on the floor) at 0.617 and 1.850 s; Zeni's
  // strikes within two frames of them.
  EXPECT_NEAR(right[0].strike_s, 0.617, 2.0 / 60);
  EXPECT_NEAR(right[0].next_strike_s, 1.850, 2.0 / 60);
  const double stance = (right[0].foot_off_s - right[0].strike_s) / right[0].stride_s();
  EXPECT_GT(stance, 0.55);
  EXPECT_LT(stance, 0.72);
}

}  // namespace
}  // namespace kinefit
