// `kinefit convert` from a C3D to OpenSim's files: walking2.c3d against OpenSim's own GRF
// and analog tables, and hand-made files for what a C3D may lack.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "io/c3d_builder.h"
#include "kinefit/common/files.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/io/sto.h"
#include "kinefit/motion/lab_files.h"
#include "run_kinefit.h"
#include "test_util.h"

namespace kinefit {
namespace {

using io::testing::C3dBuilder;
using testing::ScratchDir;
using testing::ThrowsInputError;

// OpenSim's GRF tables print 8 decimals: 1e-6 relative plus half the last digit.
bool Matches(double ours, double theirs, double& worst) {
  if (theirs != 0) worst = std::max(worst, std::abs(ours - theirs) / std::abs(theirs));
  return std::abs(ours - theirs) <= 1e-6 * std::abs(theirs) + 5e-9;
}

// Rows of OpenSim's tables: every Nth sample, and the last.
Eigen::Index SampleOfRow(std::size_t row, std::size_t rows, int every, Eigen::Index samples) {
  return row + 1 == rows ? samples - 1 : static_cast<Eigen::Index>(row) * every;
}

// Our .mot (SI, OpenSim's external-loads names) against OpenSim's table (N, mm, N·mm).
double CompareGrfMot(const io::NumericTable& mot, const io::NumericTable& ref) {
  double worst = 0;
  for (std::size_t r = 0; r < ref.time_s.size(); ++r) {
    const Eigen::Index s = SampleOfRow(r, ref.time_s.size(), 100, mot.values.rows());
    EXPECT_NEAR(mot.time_s[static_cast<std::size_t>(s)], ref.time_s[r], 1e-9);
    for (int plate = 1; plate <= 2; ++plate) {
      for (int c = 0; c < 3; ++c) {
        const std::string xyz = std::string(1, "xyz"[c]), n = std::to_string(plate), k = std::to_string(c + 1);
        const std::pair<std::string, std::string> pairs[3] = {{"ground_force_" + n + "_v" + xyz, "f" + n + "_" + k},
                                                              {"ground_force_" + n + "_p" + xyz, "p" + n + "_" + k},
                                                              {"ground_torque_" + n + "_" + xyz, "m" + n + "_" + k}};
        for (int q = 0; q < 3; ++q) {
          const int ours_col = mot.Column(pairs[q].first), ref_col = ref.Column(pairs[q].second);
          EXPECT_GE(ours_col, 0) << pairs[q].first;
          EXPECT_GE(ref_col, 0) << pairs[q].second;
          if (ours_col < 0 || ref_col < 0) return worst;
          const double ours = mot.values(s, ours_col) * (q == 0 ? 1.0 : 1e3);
          const double theirs = ref.values(static_cast<Eigen::Index>(r), ref_col);
          EXPECT_TRUE(Matches(ours, theirs, worst)) << pairs[q].first << " row " << r << ": " << ours << " vs "
                                                    << theirs;
        }
      }
    }
  }
  return worst;
}

TEST(OpenSimConvert, Walking2MatchesOpenSimsGrfAndAnalogTables) {
  const auto c3d = testing::SharedData("c3d/opensim/walking2.c3d");
  KINEFIT_REQUIRE_SHARED(c3d);
  const auto dir = ScratchDir();
  ConvertOptions o;
  o.to = "opensim";
  const ConvertSummary s = ConvertLabFile(c3d, dir / "origin", o);
  EXPECT_EQ(s.written.size(), 5u);
  const io::NumericTable mot = io::ReadSto(dir / "origin" / "walking2_grf.mot");
  ASSERT_EQ(mot.values.rows(), 9992);
  const double worst_origin = CompareGrfMot(mot, io::ReadSto(testing::SharedData("c3d/opensim/std_walking2_grfs.sto")));
  o.grf_point = "cop";
  ConvertLabFile(c3d, dir / "cop", o);
  const double worst_cop = CompareGrfMot(io::ReadSto(dir / "cop" / "walking2_grf.mot"),
                                         io::ReadSto(testing::SharedData("c3d/opensim/std_cop_walking2_grfs.sto")));
  std::printf("walking2 GRF vs OpenSim: max relative deviation %.3g (plate origin), %.3g (COP)\n", worst_origin,
              worst_cop);

  // Analog: every 1000th sample and the last, 16 digits in OpenSim's table.
  const io::NumericTable analog = io::ReadSto(dir / "origin" / "walking2_analog.sto");
  const io::NumericTable ref = io::ReadSto(testing::SharedData("c3d/opensim/std_walking2_analog.sto"));
  ASSERT_EQ(analog.labels, ref.labels);
  double worst = 0;
  for (std::size_t r = 0; r < ref.time_s.size(); ++r) {
    const Eigen::Index sample = SampleOfRow(r, ref.time_s.size(), 1000, analog.values.rows());
    EXPECT_NEAR(analog.time_s[static_cast<std::size_t>(sample)], ref.time_s[r], 1e-9);
    for (Eigen::Index c = 0; c < ref.values.cols(); ++c) {
      const double theirs = ref.values(static_cast<Eigen::Index>(r), c);
      EXPECT_TRUE(Matches(analog.values(sample, c), theirs, worst)) << ref.labels[c] << " row " << r;
    }
  }
  std::printf("walking2 analog vs OpenSim: max relative deviation %.3g\n", worst);

  // The ExternalLoads XML names columns that exist, and the .mot it names.
  const std::string xml = ReadFile(dir / "origin" / "walking2_grf.xml");
  EXPECT_NE(xml.find("<datafile>walking2_grf.mot</datafile>"), std::string::npos);
  for (const char* id : {"ground_force_2_v", "ground_force_2_p", "ground_torque_2_"}) {
    EXPECT_NE(xml.find(std::string(">") + id + "<"), std::string::npos) << id;
    EXPECT_GE(mot.Column(std::string(id) + "z"), 0) << id;
  }
  EXPECT_EQ(ReadFile(dir / "origin" / "walking2_events.csv"), "context,label,time_s,frame\n");  // walking2 has none
}

// One point, 2 channels at 2 samples per frame, 3 frames, and two events.
C3dBuilder SmallC3d(bool with_points) {
  C3dBuilder b;
  b.analog_channels = 2;
  b.samples_per_frame = 2;
  b.rate = 100;
  if (with_points) {
    b.Standard({"A"}, 3);
  } else {
    b.header_last = 3;
    b.Group(1, "POINT");
    b.Float(1, "RATE", {100});
    b.Group(2, "ANALOG");
  }
  b.Int(2, "USED", {2});
  b.Chars(2, "LABELS", {"EMG1", "EMG2"}, 4);
  b.Group(4, "EVENT");
  b.Int(4, "USED", {2});
  b.Chars(4, "CONTEXTS", {"Left", "Right"}, 5);
  b.Chars(4, "LABELS", {"Foot Strike", "Foot, Off"}, 11);
  b.Float(4, "TIMES", {0, 0.01, 0, 0.02}, {2, 2});
  for (int f = 0; f < 3; ++f) {
    if (with_points) b.data.insert(b.data.end(), {1.0 * f, 2, 3, 0});
    for (int s = 0; s < 2; ++s) b.data.insert(b.data.end(), {10.0 * f + s, -1.0});
  }
  return b;
}

TEST(OpenSimConvert, AnalogOnlyFileConvertsToStoNotTrc) {
  const auto dir = ScratchDir();
  const auto in = dir / "emg.c3d";
  WriteFileAtomic(in, SmallC3d(false).Build());
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(in, dir / "emg.trc", {}); }, {"emg.c3d", "no points"}));
  EXPECT_FALSE(std::filesystem::exists(dir / "emg.trc"));
  ConvertLabFile(in, dir / "emg.sto", {});
  const io::NumericTable t = io::ReadSto(dir / "emg.sto");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"EMG1", "EMG2"}));
  ASSERT_EQ(t.values.rows(), 6);
  EXPECT_DOUBLE_EQ(t.values(5, 0), 21.0);
  EXPECT_DOUBLE_EQ(t.time_s[5], 0.025);  // 200 Hz
  // No force plates: a .mot is refused, naming why.
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(in, dir / "emg.mot", {}); }, {"emg.c3d", "no force plates"}));
  // --to opensim writes what there is: analog and events, no TRC, no GRF.
  ConvertOptions o;
  o.to = "opensim";
  const ConvertSummary s = ConvertLabFile(in, dir / "out", o);
  ASSERT_EQ(s.written.size(), 2u);
  EXPECT_EQ(ReadFile(dir / "out" / "emg_events.csv"),
            "context,label,time_s,frame\nLeft,Foot Strike,0.00999999978,2\nRight,\"Foot, Off\",0.0199999996,3\n");
}

TEST(OpenSimConvert, EventsReachTheMeasurementsAndBackIntoAC3d) {
  const auto dir = ScratchDir();
  WriteFileAtomic(dir / "t.c3d", SmallC3d(true).Build());
  const Measurements m = LoadMeasurements(dir / "t.c3d");
  ASSERT_EQ(m.events.size(), 2u);
  EXPECT_EQ(m.events[1].context, "Right");
  EXPECT_EQ(m.events[1].label, "Foot, Off");
  EXPECT_NEAR(m.events[1].time_s, 0.02, 1e-8);
  // Through the measurements (a map would go this way): events kept, on the same clock.
  const io::C3dFile c = C3dFromMeasurements(SelectFrames(m, {1, 2}));
  EXPECT_EQ(c.first_frame, 2);
  ASSERT_EQ(c.events.size(), 2u);
  EXPECT_NEAR(c.events[0].time_s, 0.01, 1e-8);
  // C3D → C3D as it is: analogs and events too.
  ConvertLabFile(dir / "t.c3d", dir / "copy.c3d", {});
  const io::C3dFile copy = io::ReadC3d(dir / "copy.c3d");
  EXPECT_EQ(copy.events.size(), 2u);
  ASSERT_EQ(copy.analog.rows(), 6);
  EXPECT_DOUBLE_EQ(copy.analog(5, 0), 21.0);
}

TEST(OpenSimConvert, BadOptionsAreRefusedBeforeWriting) {
  const auto dir = ScratchDir();
  const auto in = dir / "t.c3d";
  WriteFileAtomic(in, SmallC3d(true).Build());
  ConvertOptions o;
  o.to = "opensim";
  o.grf_point = "heel";
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(in, dir / "out", o); }, {"--grf-point", "heel"}));
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  o.grf_point = "origin";
  o.to = "sims";
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(in, dir / "out", o); }, {"--to", "sims"}));
  o.to = "opensim";
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "x.trc", dir / "out", o); }, {"not a .c3d"}));
  // A force plate kinefit cannot compute: the error names the file and the parameter.
  C3dBuilder b = SmallC3d(true);
  b.Group(3, "FORCE_PLATFORM");
  b.Int(3, "USED", {1});
  b.Int(3, "TYPE", {6});
  WriteFileAtomic(dir / "plate.c3d", b.Build());
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "plate.c3d", dir / "out", o); },
                               {"plate.c3d", "FORCE_PLATFORM:TYPE of plate 1 is 6"}));
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(OpenSimConvert, CommandLine) {
  const auto dir = ScratchDir();
  WriteFileAtomic(dir / "t.c3d", SmallC3d(true).Build());
  const auto r = testing::RunKinefit("convert '" + (dir / "t.c3d").string() + "' --to opensim '" +
                                     (dir / "osim").string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "osim" / "t.trc"));
  EXPECT_TRUE(std::filesystem::exists(dir / "osim" / "t_analog.sto"));
  const auto info = testing::RunKinefit("c3d info '" + (dir / "t.c3d").string() + "'");
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("points: 1 at 100 Hz, 3 frames"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("analog: 2 channels at 200 Hz"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("LABELS [char 11x2]: 'Foot Strike', 'Foot, Off'"), std::string::npos) << info.output;
}

}  // namespace
}  // namespace kinefit
