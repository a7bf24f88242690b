#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/measurement_blocks.h"
#include "kinefit/io/c3d.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "run_kinefit.h"
#include "test_util.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;
using testing::ScratchDir;
using testing::ThrowsInputError;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// TRC and measurements.tsv print 12 and 17 significant digits.
constexpr double kTextTolerance_m = 1e-9;
// C3D stores float mm: 24-bit mantissa, 6e-8 relative; points here are within 2 m.
constexpr double kFloatTolerance_m = 2e-7;

io::MarkerTable SmallTable() {
  io::MarkerTable t;
  t.data_rate_hz = t.camera_rate_hz = t.orig_data_rate_hz = 100;
  t.units = "mm";
  t.marker_names = {"RASI", "LASI"};
  t.time_s = {0.0, 0.01, 0.02};
  t.frame_numbers = {1, 2, 3};
  t.xyz_m.resize(3, 6);
  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < 6; ++c) t.xyz_m(f, c) = 0.1 * c + 0.001 * f + 0.123456789;
  }
  t.xyz_m.block(1, 3, 1, 3).setConstant(kNaN);
  return t;
}

// Measurements with position, orientation and combined sensors and a dropout.
Measurements Mixed(double t0 = 0.0, double rate_hz = 100.0) {
  Measurements m;
  m.sensor_names = {"P1", "P2", "O1", "C1"};
  m.kinds = {SensorKind::kPosition, SensorKind::kPosition, SensorKind::kOrientation, SensorKind::kCombined};
  for (int f = 0; f < 5; ++f) {
    m.time_s.push_back(t0 + f / rate_hz);
    for (int s = 0; s < 4; ++s) {
      Sample x;
      x.p_world = Vec3(1.2345678 + 0.01 * f, -0.7654321 * s, 0.9 + 0.001 * s * f);
      x.R_world = ExpSO3(Vec3(0.1 * f, -0.2 * s, 0.3));
      x.quality = (f == 2 && s == 1) ? 0.0 : 1.0;
      if (!x.valid()) x.p_world.setZero();
      m.samples.push_back(x);
    }
  }
  return m;
}

TEST(LabFiles, MarkersBecomePositionSensorsAndNaNIsQualityZero) {
  const Measurements m = MeasurementsFromMarkers(SmallTable());
  ASSERT_EQ(m.num_sensors(), 2u);
  ASSERT_EQ(m.num_frames(), 3u);
  EXPECT_EQ(m.sensor_names[1], "LASI");
  EXPECT_EQ(m.kinds[0], SensorKind::kPosition);
  EXPECT_EQ(m.at(1, 1).quality, 0.0);
  EXPECT_EQ(m.at(1, 0).quality, 1.0);
  const Vec3 lasi = SmallTable().xyz_m.block<1, 3>(2, 3).transpose();
  EXPECT_EQ(m.at(2, 1).p_world, lasi);
  EXPECT_NEAR(m.rate_hz(), 100.0, 1e-9);
}

TEST(LabFiles, MarkerTimesMustIncrease) {
  io::MarkerTable t = SmallTable();
  t.time_s[2] = 0.01;
  EXPECT_TRUE(ThrowsInputError([&] { MeasurementsFromMarkers(t); }, {"TRC frame 3: time 0.01 s does not increase"}));
}

TEST(LabFiles, C3dInvalidPointsHaveQualityZeroAndTimesFollowTheFirstFrame) {
  io::C3dFile c;
  c.point_rate_hz = 50;
  c.first_frame = 11;
  c.point_labels = {"A", "B"};
  c.points_m = Eigen::MatrixXd::Constant(2, 6, 0.5);
  c.residuals = Eigen::MatrixXd::Constant(2, 2, 0.8);
  c.residuals(1, 0) = -1;  // invalid although the coordinates are finite
  c.points_m.block(0, 3, 1, 3).setConstant(kNaN);
  const Measurements m = MeasurementsFromC3d(c);
  EXPECT_NEAR(m.time_s[0], 0.2, 1e-15);  // (11 - 1) / 50
  EXPECT_NEAR(m.time_s[1], 0.22, 1e-15);
  EXPECT_EQ(m.at(0, 0).quality, 1.0);
  EXPECT_EQ(m.at(0, 1).quality, 0.0);
  EXPECT_EQ(m.at(1, 0).quality, 0.0);
  EXPECT_EQ(m.at(1, 1).quality, 1.0);
  c.point_rate_hz = 0;
  EXPECT_TRUE(ThrowsInputError([&] { MeasurementsFromC3d(c); }, {"C3D point rate is 0 Hz"}));
}

TEST(LabFiles, OrientationsAreTurnedIntoTheWorld) {
  io::OrientationTable t;
  t.rate_hz = 100;
  t.labels = {"pelvis_imu", "femur_r_imu"};
  t.time_s = {0.0, 0.01};
  for (int i = 0; i < 4; ++i) t.q.push_back(QuatFromMatrix(ExpSO3(Vec3(0.1 * i, 0.2, -0.3))));
  const Mat3 R_opensim_file = AxisRotation(0, -M_PI / 2);  // OpenSense's sensor_to_opensim_rotations
  const Measurements m = MeasurementsFromOrientations(t, R_opensim_file);
  ASSERT_EQ(m.num_sensors(), 2u);
  EXPECT_EQ(m.kinds[1], SensorKind::kOrientation);
  EXPECT_LT((m.at(1, 0).R_world - R_opensim_file * ExpSO3(Vec3(0.2, 0.2, -0.3))).norm(), 1e-12);
  // The file's up (z) is OpenSim's y.
  EXPECT_LT((R_opensim_file * Vec3::UnitZ() - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_LT((MeasurementsFromOrientations(t).at(0, 1).R_world - ExpSO3(Vec3(0.1, 0.2, -0.3))).norm(), 1e-12);
}

TEST(LabFiles, TrcRoundTripThroughMeasurements) {
  const Measurements m = MeasurementsFromMarkers(SmallTable());
  const io::MarkerTable back_table = io::ParseTrc(io::FormatTrc(MarkerTableFromMeasurements(m, 100), "mm"), "rt.trc");
  const Measurements back = MeasurementsFromMarkers(back_table);
  ASSERT_EQ(back.num_frames(), m.num_frames());
  ASSERT_EQ(back.sensor_names, m.sensor_names);
  EXPECT_EQ(back_table.data_rate_hz, 100);
  for (std::size_t i = 0; i < m.samples.size(); ++i) {
    EXPECT_EQ(back.samples[i].quality, m.samples[i].quality) << i;
    EXPECT_LT((back.samples[i].p_world - m.samples[i].p_world).norm(), kTextTolerance_m) << i;
  }
  EXPECT_TRUE(ThrowsInputError([&] { MarkerTableFromMeasurements(SelectFrames(m, {0}), 0.0); }, {"needs a frame rate"}));
}

TEST(LabFiles, MeasurementsToC3dAndBackWithinFloatPrecision) {
  const Measurements m = Mixed(0.5, 100.0);
  std::vector<std::string> warnings;
  const io::C3dFile c = C3dFromMeasurements(m, 100.0, &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(c.first_frame, 51);  // 0.5 s at 100 Hz
  EXPECT_EQ(c.point_labels, (std::vector<std::string>{"P1", "P2", "C1"}));  // O1 has no position
  const Measurements back = MeasurementsFromC3d(io::ParseC3d(io::FormatC3d(c), "rt.c3d"));
  ASSERT_EQ(back.num_frames(), m.num_frames());
  ASSERT_EQ(back.num_sensors(), 3u);
  const std::size_t source[] = {0, 1, 3};
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    EXPECT_NEAR(back.time_s[f], m.time_s[f], 1e-12);
    for (std::size_t k = 0; k < 3; ++k) {
      const Sample& a = m.at(f, source[k]);
      const Sample& b = back.at(f, k);
      EXPECT_EQ(b.quality, a.quality) << f << " " << k;
      if (a.valid()) EXPECT_LT((b.p_world - a.p_world).norm(), kFloatTolerance_m) << f << " " << k;
    }
  }
}

// A C3D read in blocks (OpenC3dBlocks) gives LoadMeasurements's frames, times (from the
// first frame), gaps, dropped implausible samples, events and warnings.
TEST(LabFiles, C3dBlocksAreTheFramesOfTheWholeFile) {
  io::C3dFile c;
  c.point_rate_hz = 50;
  c.first_frame = 11;
  c.point_labels = {"A", "B", "C"};
  const int frames = 23;
  c.points_m.resize(frames, 9);
  c.residuals = Eigen::MatrixXd::Constant(frames, 3, 0.5);
  for (int f = 0; f < frames; ++f) {
    for (int k = 0; k < 9; ++k) c.points_m(f, k) = 0.1 * k + 0.01 * f + 0.123456;
  }
  c.points_m.block(3, 0, 5, 3).setConstant(kNaN);  // a gap across two blocks of 4
  c.points_m(17, 8) = 5e4;                         // 50 km: dropped as implausible
  c.events.push_back({"Left", "Foot Strike", 0.3});
  const std::filesystem::path path = ScratchDir() / "blocks.c3d";
  io::WriteC3d(path, c);
  std::vector<std::string> warnings;
  const Measurements whole = LoadMeasurements(path, &warnings);
  ASSERT_EQ(whole.num_frames(), static_cast<std::size_t>(frames));
  const std::unique_ptr<FrameBlocks> blocks = OpenLabFileBlocks(path, 4);
  ASSERT_NE(blocks, nullptr);
  EXPECT_EQ(blocks->sensors().sensor_names, whole.sensor_names);
  EXPECT_EQ(blocks->sensors().kinds, whole.kinds);
  ASSERT_EQ(blocks->sensors().events.size(), 1u);
  EXPECT_EQ(blocks->sensors().events[0].label, "Foot Strike");
  for (int pass = 0; pass < 2; ++pass) {
    blocks->Rewind();
    Measurements block;
    std::size_t at = 0;
    while (blocks->Next(block)) {
      ASSERT_LE(block.num_frames(), 4u);
      for (std::size_t f = 0; f < block.num_frames(); ++f, ++at) {
        ASSERT_LT(at, whole.num_frames());
        EXPECT_EQ(block.time_s[f], whole.time_s[at]) << at;
        for (std::size_t k = 0; k < whole.num_sensors(); ++k) {
          EXPECT_EQ(block.at(f, k).quality, whole.at(at, k).quality) << at << " " << k;
          EXPECT_EQ(block.at(f, k).p_world, whole.at(at, k).p_world) << at << " " << k;
        }
      }
    }
    EXPECT_EQ(at, whole.num_frames());
    EXPECT_EQ(blocks->Warnings(), warnings);
  }
  EXPECT_EQ(whole.at(5, 0).quality, 0.0);
  EXPECT_EQ(whole.at(17, 2).quality, 0.0);
  EXPECT_FALSE(warnings.empty()) << "the implausible sample is reported";
  EXPECT_EQ(OpenLabFileBlocks(ScratchDir() / "trial.sto"), nullptr);
}

TEST(LabFiles, C3dNeedsEvenlySpacedFramesAndShiftsOddStarts) {
  Measurements m = Mixed();
  m.time_s[3] += 0.002;
  EXPECT_TRUE(ThrowsInputError([&] { C3dFromMeasurements(m, 100.0); }, {"C3D holds evenly spaced frames", "frame 4"}));
  std::vector<std::string> warnings;
  const io::C3dFile c = C3dFromMeasurements(Mixed(0.0123), 100.0, &warnings);
  EXPECT_EQ(c.first_frame, 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("not a whole frame number"));
}

TEST(LabFiles, OpenSenseRoundTripThroughMeasurements) {
  const Measurements m = Mixed();
  std::vector<std::string> warnings;
  const io::OrientationTable t = OrientationTableFromMeasurements(m, 100.0, Mat3::Identity(), &warnings);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"O1", "C1"}));
  EXPECT_TRUE(warnings.empty());
  const Measurements back = MeasurementsFromOrientations(io::ParseOpenSenseQuaternions(io::FormatOpenSenseQuaternions(t), "rt.sto"));
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    EXPECT_LT((back.at(f, 0).R_world - m.at(f, 2).R_world).norm(), 1e-13);
    EXPECT_LT((back.at(f, 1).R_world - m.at(f, 3).R_world).norm(), 1e-13);
  }
  EXPECT_TRUE(ThrowsInputError([&] { OrientationTableFromMeasurements(MeasurementsFromMarkers(SmallTable())); },
                               {"no orientation (or combined) sensors"}));
}

TEST(LabFiles, EveryNthFrameKeepsTheFirstAndTheLast) {
  EXPECT_EQ(EveryNthFrame(10, 3), (std::vector<std::size_t>{0, 3, 6, 9}));
  EXPECT_EQ(EveryNthFrame(11, 3), (std::vector<std::size_t>{0, 3, 6, 9, 10}));
  EXPECT_EQ(EveryNthFrame(1, 5), (std::vector<std::size_t>{0}));
  EXPECT_EQ(EveryNthFrame(4, 1).size(), 4u);
  EXPECT_TRUE(ThrowsInputError([] { EveryNthFrame(4, 0); }, {"--every must be a whole number >= 1, got 0"}));
}

TEST(LabFiles, LoadMeasurementsDispatchesOnTheExtension) {
  const auto dir = ScratchDir();
  const Measurements mixed = Mixed();
  io::WriteTrc(dir / "m.trc", SmallTable());
  io::WriteC3d(dir / "m.C3D", C3dFromMeasurements(mixed));
  io::WriteOpenSenseQuaternions(dir / "q.sto", OrientationTableFromMeasurements(mixed));
  WriteMeasurements(dir / "m.tsv", mixed);
  EXPECT_EQ(LoadLabData(dir / "m.trc").format, LabFormat::kTrc);
  EXPECT_EQ(LoadLabData(dir / "m.trc").measurements.num_sensors(), 2u);
  const LabData c3d = LoadLabData(dir / "m.C3D");
  EXPECT_EQ(c3d.format, LabFormat::kC3d);
  EXPECT_EQ(c3d.rate_hz, 100);
  const LabData q = LoadLabData(dir / "q.sto");
  EXPECT_EQ(q.format, LabFormat::kOpenSense);
  EXPECT_EQ(q.measurements.kinds[0], SensorKind::kOrientation);
  EXPECT_EQ(LoadMeasurements(dir / "m.tsv").num_sensors(), 4u);
  std::filesystem::create_directories(dir / "synth");
  WriteMeasurements(dir / "synth" / "measurements.tsv", mixed);
  EXPECT_EQ(LoadLabData(dir / "synth").format, LabFormat::kKinefit);

  WriteFileAtomic(dir / "angles.sto", "version=1\nendheader\ntime\tq1\n0\t1\n");
  WriteFileAtomic(dir / "angles.mot", "version=1\nendheader\ntime\tq1\n0\t1\n");
  WriteFileAtomic(dir / "x.csv", "time,a\n");
  EXPECT_TRUE(ThrowsInputError([&] { LoadMeasurements(dir / "angles.sto"); }, {"angles.sto: an OpenSim table of numbers", "DataType=Quaternion"}));
  EXPECT_TRUE(ThrowsInputError([&] { LoadMeasurements(dir / "angles.mot"); }, {"angles.mot", "--reference"}));
  EXPECT_TRUE(ThrowsInputError([&] { LoadMeasurements(dir / "x.csv"); }, {"x.csv: unknown measurement format '.csv'", ".c3d, .trc"}));
  EXPECT_TRUE(ThrowsInputError([&] { LoadMeasurements(dir / "missing.trc"); }, {"missing.trc"}));
}

// --- kinefit convert (the library call) ------------------------------------------------

TEST(Convert, UnsupportedOutputsFailAndWriteNothing) {
  const auto dir = ScratchDir();
  io::WriteTrc(dir / "in.trc", SmallTable());
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "out.mot", {}); }, {"joint angles (.mot) come from 'kinefit ik'"}));
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "out.csv", {}); }, {"unknown output format '.csv'"}));
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "out.sto", {}); }, {"no orientation (or combined) sensors"}));
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "in.trc", {}); }, {"is the input file"}));
  ConvertOptions every0;
  every0.every = 0;
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "out.tsv", every0); }, {"--every"}));
  for (const char* name : {"out.mot", "out.csv", "out.sto", "out.tsv"}) EXPECT_FALSE(std::filesystem::exists(dir / name)) << name;
}

TEST(Convert, TsvNamesMustBeWritable) {
  const auto dir = ScratchDir();
  io::MarkerTable t = SmallTable();
  t.marker_names[1] = "Long name";
  io::WriteTrc(dir / "in.trc", t);
  EXPECT_TRUE(ThrowsInputError([&] { ConvertLabFile(dir / "in.trc", dir / "out.tsv", {}); },
                               {"sensor 'Long name'", "cannot be empty or hold spaces", "--map"}));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.tsv"));
  EXPECT_NO_THROW(ConvertLabFile(dir / "in.trc", dir / "out.trc", {}));  // TRC holds spaces
}

TEST(Convert, MeasurementsToC3dToMeasurementsKeepsEveryNthFrame) {
  const auto dir = ScratchDir();
  WriteMeasurements(dir / "in.tsv", Mixed());
  ConvertOptions o;
  o.every = 2;
  const ConvertSummary s = ConvertLabFile(dir / "in.tsv", dir / "out.c3d", o);
  EXPECT_EQ(s.frames_in, 5u);
  EXPECT_EQ(s.frames_out, 3u);  // frames 0, 2, 4
  EXPECT_EQ(s.sensors_out, 3u);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_THAT(s.warnings[0], HasSubstr("O1, C1"));  // orientations dropped
  ConvertLabFile(dir / "out.c3d", dir / "back.tsv", {});
  const Measurements back = ReadMeasurements(dir / "back.tsv");
  const Measurements in = Mixed();
  ASSERT_EQ(back.num_frames(), 3u);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_NEAR(back.time_s[f], in.time_s[2 * f], 1e-12);
    EXPECT_LT((back.at(f, 0).p_world - in.at(2 * f, 0).p_world).norm(), kFloatTolerance_m);
  }
  EXPECT_EQ(back.at(1, 1).quality, 0.0);  // the dropout of P2 at frame 2
}

// --- Real files ---------------------------------------------------------------------------

TEST(RealData, WalkingC3dToTrcMatchesOpenSimsReference) {
  const auto c3d = testing::SharedData("c3d/opensim/walking2.c3d");
  const auto reference = testing::SharedData("c3d/opensim/std_walking2_markers.trc");
  KINEFIT_REQUIRE_SHARED(c3d);
  const auto dir = ScratchDir();
  ConvertOptions o;
  o.every = 10;
  const ConvertSummary s = ConvertLabFile(c3d, dir / "walking2.trc", o);
  EXPECT_EQ(s.frames_in, 1249u);
  const io::MarkerTable mine = io::ReadTrc(dir / "walking2.trc"), std = io::ReadTrc(reference);
  ASSERT_EQ(mine.num_frames(), std.num_frames());  // 126: every 10th and the last
  ASSERT_EQ(mine.marker_names, std.marker_names);
  EXPECT_EQ(mine.data_rate_hz, 25);
  int compared = 0;
  for (int f = 0; f < mine.num_frames(); ++f) {
    EXPECT_NEAR(mine.time_s[f], std.time_s[f], 1e-9) << f;
    for (Eigen::Index c = 0; c < mine.xyz_m.cols(); ++c) {
      const double a = mine.xyz_m(f, c), b = std.xyz_m(f, c);
      ASSERT_EQ(std::isnan(a), std::isnan(b)) << "frame " << f << " column " << c;
      if (std::isnan(a)) continue;
      ASSERT_NEAR(a, b, std::max(1e-4 * std::abs(b), 1e-6)) << "frame " << f << " column " << c;  // 5 digits
      ++compared;
    }
  }
  EXPECT_GT(compared, 5000);
}

TEST(RealData, C3dToTrcEqualsTheC3dReadersValues) {
  const auto path = testing::SharedData("gait/pycgm-plugin-gait/Movement_trial.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const auto dir = ScratchDir();
  ConvertOptions o;
  o.trc_units = "m";
  ConvertLabFile(path, dir / "movement.trc", o);
  const io::C3dFile c3d = io::ReadC3d(path);
  const io::MarkerTable trc = io::ReadTrc(dir / "movement.trc");
  ASSERT_EQ(trc.marker_names, c3d.point_labels);
  ASSERT_EQ(trc.num_frames(), c3d.num_frames());
  EXPECT_EQ(trc.frame_numbers.front(), 695);
  EXPECT_NEAR(trc.time_s.front(), 694.0 / 120.0, 1e-9);
  for (Eigen::Index i = 0; i < c3d.points_m.size(); ++i) {
    const double a = trc.xyz_m.data()[i], b = c3d.points_m.data()[i];
    ASSERT_EQ(std::isnan(a), std::isnan(b)) << i;
    if (!std::isnan(b)) ASSERT_NEAR(a, b, 1e-11 * std::max(1.0, std::abs(b))) << i;  // 12 digits
  }
  // And through Measurements: the same values, invalid points at quality 0.
  const Measurements m = LoadMeasurements(path);
  ASSERT_EQ(m.num_sensors(), 239u);
  for (std::size_t f = 0; f < m.num_frames(); f += 7) {
    for (std::size_t k = 0; k < m.num_sensors(); ++k) {
      const auto r = static_cast<Eigen::Index>(f), c = static_cast<Eigen::Index>(3 * k);
      EXPECT_EQ(m.at(f, k).valid(), !std::isnan(c3d.points_m(r, c)));
      if (m.at(f, k).valid()) EXPECT_EQ(m.at(f, k).p_world.x(), c3d.points_m(r, c));
    }
  }
}

// A TRC whose times are rounded to 1 ms (60 Hz) goes into C3D's frame clock and back.
TEST(RealData, Gait2354WalkToC3dAndBack) {
  const auto path = testing::SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const auto dir = ScratchDir();
  const ConvertSummary s = ConvertLabFile(path, dir / "walk.c3d", {});
  EXPECT_EQ(s.frames_out, 151u);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_THAT(s.warnings.back(), HasSubstr("moved onto the C3D's 60 Hz clock"));
  const Measurements trc = LoadMeasurements(path), c3d = LoadMeasurements(dir / "walk.c3d");
  ASSERT_EQ(c3d.sensor_names, trc.sensor_names);
  ASSERT_EQ(c3d.num_frames(), trc.num_frames());
  for (std::size_t f = 0; f < trc.num_frames(); ++f) {
    EXPECT_NEAR(c3d.time_s[f], f / 60.0, 1e-12);
    EXPECT_NEAR(c3d.time_s[f], trc.time_s[f], 0.5e-3);
    for (std::size_t k = 0; k < trc.num_sensors(); ++k) {
      ASSERT_EQ(c3d.at(f, k).valid(), trc.at(f, k).valid());
      ASSERT_LT((c3d.at(f, k).p_world - trc.at(f, k).p_world).norm(), kFloatTolerance_m);
    }
  }
}

TEST(RealData, OpenSenseFileReadsAsOrientationSensors) {
  const auto path = testing::SharedData("imu/opensense/walking_orientations.sto");
  KINEFIT_REQUIRE_SHARED(path);
  const LabData d = LoadLabData(path);
  EXPECT_EQ(d.format, LabFormat::kOpenSense);
  EXPECT_EQ(d.rate_hz, 100);
  EXPECT_EQ(d.measurements.num_sensors(), 8u);
  EXPECT_EQ(d.measurements.num_frames(), 2432u);
  // The file's world is z up: the upright segments' IMUs have their x-axis along +z when
  // the subject stands (first frame, as in placement_orientations.sto).
  for (const char* imu : {"pelvis_imu", "femur_r_imu", "tibia_r_imu", "femur_l_imu", "tibia_l_imu", "torso_imu"}) {
    const int s = d.measurements.FindSensor(imu);
    ASSERT_GE(s, 0) << imu;
    EXPECT_GT(d.measurements.at(0, static_cast<std::size_t>(s)).R_world(2, 0), 0.9) << imu;
  }
}

}  // namespace
}  // namespace kinefit
