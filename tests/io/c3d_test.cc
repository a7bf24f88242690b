#include "kinefit/io/c3d.h"
#include "kinefit/io/c3d_reader.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "io/c3d_builder.h"
#include "io/io_test_util.h"
#include "kinefit/common/files.h"
#include "kinefit/io/trc.h"

namespace kinefit::io {
namespace {

using testing::C3dBuilder;
using testing::ScratchDir;
using testing::SharedData;
using testing::ThrowsInputError;

// Float32 storage: ~6e-8 relative; allow a little more for the mm <-> m conversion.
constexpr double kFloatRel = 1e-6;
// The tolerance of BTK's assertions on the c3d.org samples (values printed to 4 decimals).
constexpr double kBtkTol = 1e-4;
// Analog expectations are printed to 4 decimals of a value that is exact in float only
// to ~1e-6 relative (-26.6599 for -26.66): one count is 0.43 units, so this is still strict.
constexpr double kAnalogTol = 1e-3;
// Event times pass through float32 seconds.
constexpr double kEventTol_s = 1e-5;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool ContainsWarning(const C3dFile& f, std::string_view fragment) {
  for (const auto& w : f.warnings) {
    if (w.find(fragment) != std::string::npos) return true;
  }
  return false;
}

// --- Writer round trips ---------------------------------------------------------------

C3dFile SampleFile() {
  C3dFile f;
  f.point_rate_hz = 100;
  f.first_frame = 7;
  f.point_scale = -0.05;
  f.point_units = "mm";
  f.max_interpolation_gap = 10;
  f.point_labels = {"RASI", "LASI", "Long marker name with spaces"};
  f.point_descriptions = {"right ASIS", "", "third"};
  const int frames = 20, points = 3;
  f.points_m.resize(frames, 3 * points);
  f.residuals.resize(frames, points);
  f.camera_masks.resize(frames, points);
  for (int r = 0; r < frames; ++r) {
    for (int p = 0; p < points; ++p) {
      for (int c = 0; c < 3; ++c) f.points_m(r, 3 * p + c) = 0.1 * (p + 1) + 0.01 * r - 0.3 * c + 1.234567e-4;
      f.residuals(r, p) = 0.05 * ((r + p) % 30);  // mm, multiples of the scale
      f.camera_masks(r, p) = (r * 7 + p) % 128;
    }
  }
  f.points_m.block(3, 3, 1, 3).setConstant(kNaN);
  f.residuals(3, 1) = -1;
  f.camera_masks(3, 1) = 0;
  f.analog_rate_hz = 400;
  f.analog_labels = {"Fz1", "EMG"};
  f.analog_units = {"N", "V"};
  f.analog_descriptions = {"force", "emg"};
  f.analog.resize(frames * 4, 2);
  for (int s = 0; s < frames * 4; ++s) {
    f.analog(s, 0) = 700.25 + s;
    f.analog(s, 1) = std::sin(s * 0.1) * 1e-3;
  }
  f.events = {{"Left", "Foot Strike", 0.1234}, {"Right", "Foot Off", 75.5}, {"General", "Event", 0.15}};
  return f;
}

void ExpectSamePoints(const C3dFile& a, const C3dFile& b, double rel) {
  ASSERT_EQ(a.points_m.rows(), b.points_m.rows());
  ASSERT_EQ(a.points_m.cols(), b.points_m.cols());
  for (Eigen::Index i = 0; i < a.points_m.size(); ++i) {
    const double x = a.points_m.data()[i], y = b.points_m.data()[i];
    if (std::isnan(y)) {
      ASSERT_TRUE(std::isnan(x)) << i;
    } else {
      ASSERT_NEAR(x, y, rel * std::max(1.0, std::abs(y))) << i;
    }
  }
}

TEST(C3dWriter, RoundTrip) {
  const C3dFile in = SampleFile();
  const C3dFile out = ParseC3d(FormatC3d(in), "roundtrip.c3d");
  EXPECT_TRUE(out.warnings.empty()) << ::testing::PrintToString(out.warnings);
  EXPECT_EQ(out.processor, C3dFile::Processor::kIntel);
  EXPECT_TRUE(out.float_data);
  EXPECT_DOUBLE_EQ(out.point_scale, static_cast<float>(-0.05));
  EXPECT_EQ(out.point_rate_hz, 100);
  EXPECT_EQ(out.first_frame, 7);
  EXPECT_EQ(out.max_interpolation_gap, 10);
  EXPECT_EQ(out.point_units, "mm");
  EXPECT_EQ(out.point_labels, in.point_labels);
  EXPECT_EQ(out.point_descriptions, in.point_descriptions);
  ExpectSamePoints(out, in, kFloatRel);
  ASSERT_EQ(out.residuals.rows(), 20);
  for (int r = 0; r < 20; ++r) {
    for (int p = 0; p < 3; ++p) {
      EXPECT_NEAR(out.residuals(r, p), in.residuals(r, p), 0.05 / 2 + 1e-9) << r << "," << p;
      EXPECT_EQ(out.camera_masks(r, p), in.camera_masks(r, p)) << r << "," << p;
    }
  }
  EXPECT_EQ(out.analog_rate_hz, 400);
  EXPECT_EQ(out.analog_samples_per_frame, 4);
  EXPECT_EQ(out.analog_labels, in.analog_labels);
  EXPECT_EQ(out.analog_units, in.analog_units);
  EXPECT_EQ(out.analog_descriptions, in.analog_descriptions);
  ASSERT_EQ(out.analog.rows(), 80);
  EXPECT_TRUE(out.analog.isApprox(in.analog, kFloatRel));
  ASSERT_EQ(out.events.size(), 3u);  // sorted by time
  EXPECT_EQ(out.events[0].label, "Foot Strike");
  EXPECT_EQ(out.events[0].context, "Left");
  EXPECT_NEAR(out.events[0].time_s, 0.1234, kEventTol_s);
  EXPECT_EQ(out.events[1].label, "Event");
  EXPECT_NEAR(out.events[2].time_s, 75.5, kEventTol_s);
  EXPECT_EQ(out.PointIndex("LASI"), 1);
  EXPECT_EQ(out.AnalogIndex("EMG"), 1);
  ASSERT_NE(out.Find("point", "labels"), nullptr);
  EXPECT_EQ(out.Find("POINT", "LABELS")->dims, (std::vector<int>{28, 3}));
  EXPECT_EQ(out.Find("MANUFACTURER", "SOFTWARE")->strings, (std::vector<std::string>{"kinefit"}));
}

TEST(C3dWriter, WriteReadFileAndRewriteIsStable) {
  const auto path = ScratchDir() / "sub" / "trial.c3d";
  WriteC3d(path, SampleFile());
  const C3dFile once = ReadC3d(path);
  const std::string again = FormatC3d(once);
  EXPECT_EQ(again, ReadFile(path));  // a second generation writes the same bytes
  EXPECT_EQ(again.size() % 512, 0u);
}

TEST(C3dWriter, ConvertsMetresToMillimetresAndResidualUnits) {
  C3dFile in = SampleFile();
  in.point_units = "m";  // residuals are then in metres
  in.residuals.setConstant(0.002);
  in.point_scale = -0.001;  // in mm after conversion? no: the scale is in file units, re-picked
  const C3dFile out = ParseC3d(FormatC3d(in), "m.c3d");
  EXPECT_EQ(out.point_units, "mm");
  ExpectSamePoints(out, in, kFloatRel);
  for (int r = 0; r < out.residuals.rows(); ++r) {
    if (r == 3) continue;
    EXPECT_NEAR(out.residuals(r, 0), 2.0, 0.001) << r;  // 2 mm
  }
}

TEST(C3dWriter, ManyPointsUseLabels2) {
  C3dFile in;
  in.point_rate_hz = 60;
  const int points = 300;
  for (int p = 0; p < points; ++p) in.point_labels.push_back("M" + std::to_string(p));
  in.points_m = Eigen::MatrixXd::Random(2, 3 * points);
  const C3dFile out = ParseC3d(FormatC3d(in), "many.c3d");
  EXPECT_EQ(out.point_labels, in.point_labels);
  ASSERT_NE(out.Find("POINT", "LABELS2"), nullptr);
  EXPECT_EQ(out.Find("POINT", "LABELS")->strings.size(), 255u);
  EXPECT_EQ(out.Find("POINT", "LABELS2")->strings.size(), 45u);
  ExpectSamePoints(out, in, kFloatRel);
  EXPECT_TRUE(out.warnings.empty()) << out.warnings.front();
}

// A parameter section far beyond 32 kB (2000 points with labels and descriptions: about
// 150 blocks, a block count above 127 that a signed byte would make negative, and
// parameter offsets that only add up past 32767) reads back whole.
TEST(C3dWriter, ParameterSectionsBeyond32KilobytesRoundTrip) {
  C3dFile in;
  in.point_rate_hz = 100;
  const int points = 2000;
  for (int p = 0; p < points; ++p) {
    in.point_labels.push_back(fmt::format("Marker_{:04d}", p));
    in.point_descriptions.push_back(fmt::format("description of marker {:04d}, padded", p));
  }
  in.points_m = Eigen::MatrixXd::Random(3, 3 * points);
  const std::string bytes = FormatC3d(in);
  const auto blocks = static_cast<unsigned char>(bytes[512 + 2]);
  EXPECT_GT(blocks * 512u, 64u * 1024u) << "the test needs a section beyond 64 kB";
  const C3dFile out = ParseC3d(bytes, "big_params.c3d");
  EXPECT_EQ(out.point_labels, in.point_labels);
  EXPECT_EQ(out.point_descriptions, in.point_descriptions);
  ExpectSamePoints(out, in, kFloatRel);
  EXPECT_TRUE(out.warnings.empty()) << out.warnings.front();
  // And once more through the writer: the same bytes.
  EXPECT_EQ(FormatC3d(out), bytes);
}

TEST(C3dWriter, MoreThan65535FramesUseTrialFieldsAndFloatFrames) {
  C3dFile in;
  in.point_rate_hz = 1000;
  in.first_frame = 100000;
  in.point_labels = {"A"};
  const int frames = 70000;
  in.points_m.resize(frames, 3);
  for (int r = 0; r < frames; ++r) in.points_m.row(r) << r * 1e-3, 1, 2;
  const C3dFile out = ParseC3d(FormatC3d(in), "long.c3d");
  EXPECT_EQ(out.num_frames(), frames);
  EXPECT_EQ(out.first_frame, 100000);
  EXPECT_EQ(out.Find("POINT", "FRAMES")->type, 4);
  EXPECT_NEAR(out.points_m(frames - 1, 0), (frames - 1) * 1e-3, kFloatRel * frames);
  // The header's 16-bit frame range wraps/caps; the TRIAL fields hold the truth.
  EXPECT_TRUE(ContainsWarning(out, "header")) << ::testing::PrintToString(out.warnings);
}

TEST(C3dWriter, RefusesInconsistentFiles) {
  C3dFile f = SampleFile();
  f.points_m.resize(20, 8);
  EXPECT_TRUE(ThrowsInputError([&] { FormatC3d(f); }, {"points_m has 8 columns"}));
  f = SampleFile();
  f.analog_rate_hz = 250;
  EXPECT_TRUE(ThrowsInputError([&] { FormatC3d(f); }, {"whole multiple"}));
  f = SampleFile();
  f.analog.resize(79, 2);
  EXPECT_TRUE(ThrowsInputError([&] { FormatC3d(f); }, {"79 samples"}));
  f = SampleFile();
  f.point_rate_hz = 0;
  EXPECT_THROW(FormatC3d(f), InputError);
  f = SampleFile();
  f.residuals.resize(2, 2);
  EXPECT_THROW(FormatC3d(f), InputError);
  f = SampleFile();
  f.point_labels[0] = std::string(300, 'x');
  EXPECT_TRUE(ThrowsInputError([&] { FormatC3d(f); }, {"300 characters"}));
}

// --- Reader on hand-made files in every encoding ---------------------------------------

C3dBuilder TwoPointFile(C3dBuilder::Encoding encoding, bool float_data) {
  C3dBuilder b;
  b.encoding = encoding;
  b.float_data = float_data;
  b.scale = float_data ? -0.5 : 0.5;
  b.rate = 50;
  b.analog_channels = 2;
  b.samples_per_frame = 2;
  b.Standard({"HEEL", "TOE"}, 3);
  b.params[3].locked = true;  // POINT:RATE
  b.Int(2, "USED", {2});
  b.Float(2, "RATE", {100});
  b.Chars(2, "LABELS", {"EMG1", "EMG2"}, 4);
  b.Float(2, "SCALE", {2.0, -0.5});
  b.Float(2, "GEN_SCALE", {0.1});
  b.Int(2, "OFFSET", {10, -4});
  b.Group(3, "EVENT");
  b.Int(3, "USED", {2});
  b.Chars(3, "CONTEXTS", {"Left", "Right"}, 5);
  b.Chars(3, "LABELS", {"Foot Strike", "Foot Off"}, 11);
  b.Float(3, "TIMES", {0, 0.02, 1, 0.5}, {2, 2});  // [minutes, seconds]
  b.Group(4, "FORCE_PLATFORM");
  b.Float(4, "CORNERS", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, {3, 2, 2});
  b.params.push_back({4, "FLAGS", 1, {3}, {-1, 0, 127}, "", false, "byte values"});
  for (int f = 0; f < 3; ++f) {
    // HEEL valid (residual 4 units, cameras 0b101), TOE invalid in frame 1.
    b.data.insert(b.data.end(), {10.0 + f, -20.0, 30.0, static_cast<double>((5 << 8) | 4)});
    if (f == 1) {
      b.data.insert(b.data.end(), {0, 0, 0, -1});
    } else {
      b.data.insert(b.data.end(), {1.0, 2.0, 3.0, 0});
    }
    for (int s = 0; s < 2; ++s) b.data.insert(b.data.end(), {20.0 + s + 2 * f, -6.0});
  }
  return b;
}

TEST(C3dReader, AllSixEncodingsOfAHandMadeFile) {
  for (auto encoding : {C3dBuilder::Encoding::kIntel, C3dBuilder::Encoding::kDec, C3dBuilder::Encoding::kMips}) {
    for (bool float_data : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "encoding " << static_cast<int>(encoding) << " float " << float_data);
      C3dBuilder b = TwoPointFile(encoding, float_data);
      const C3dFile f = ParseC3d(b.Build(), "hand.c3d");
      EXPECT_TRUE(f.warnings.empty()) << ::testing::PrintToString(f.warnings);
      EXPECT_EQ(static_cast<int>(f.processor), static_cast<int>(encoding));
      EXPECT_EQ(f.float_data, float_data);
      EXPECT_EQ(f.point_rate_hz, 50);
      EXPECT_EQ(f.point_labels, (std::vector<std::string>{"HEEL", "TOE"}));
      ASSERT_EQ(f.num_frames(), 3);
      const double k = float_data ? 1.0 : 0.5;  // int16 samples are scaled by POINT:SCALE
      EXPECT_DOUBLE_EQ(f.points_m(2, 0), (10.0 + 2) * k * 1e-3);
      EXPECT_DOUBLE_EQ(f.points_m(2, 1), -20.0 * k * 1e-3);
      EXPECT_DOUBLE_EQ(f.residuals(0, 0), 4 * 0.5);
      EXPECT_EQ(f.camera_masks(0, 0), 5);
      EXPECT_TRUE(std::isnan(f.points_m(1, 3)));
      EXPECT_EQ(f.residuals(1, 1), -1);
      EXPECT_EQ(f.camera_masks(1, 1), 0);
      EXPECT_DOUBLE_EQ(f.points_m(2, 5), 3.0 * k * 1e-3);
      EXPECT_EQ(f.residuals(2, 1), 0);
      // Analog: (raw - offset) * scale * gen_scale.
      ASSERT_EQ(f.analog.rows(), 6);
      ASSERT_EQ(f.analog.cols(), 2);
      EXPECT_NEAR(f.analog(5, 0), (25.0 - 10) * 2.0 * 0.1, 1e-6);
      EXPECT_NEAR(f.analog(5, 1), (-6.0 + 4) * -0.5 * 0.1, 1e-6);
      EXPECT_EQ(f.analog_rate_hz, 100);
      EXPECT_EQ(f.analog_labels, (std::vector<std::string>{"EMG1", "EMG2"}));
      ASSERT_EQ(f.events.size(), 2u);
      EXPECT_EQ(f.events[0].context, "Left");
      EXPECT_EQ(f.events[0].label, "Foot Strike");
      EXPECT_NEAR(f.events[0].time_s, 0.02, kEventTol_s);
      EXPECT_NEAR(f.events[1].time_s, 60.5, kEventTol_s);
      // Parameters of every type, multi-dimensional, locked.
      const C3dParameter* rate = f.Find("POINT", "RATE");
      ASSERT_NE(rate, nullptr);
      EXPECT_TRUE(rate->locked);
      EXPECT_FALSE(f.Find("POINT", "USED")->locked);
      const C3dParameter* corners = f.Find("FORCE_PLATFORM", "CORNERS");
      ASSERT_NE(corners, nullptr);
      EXPECT_EQ(corners->dims, (std::vector<int>{3, 2, 2}));
      ASSERT_EQ(corners->numbers.size(), 12u);
      EXPECT_DOUBLE_EQ(corners->numbers[11], 12.0);
      const C3dParameter* flags = f.Find("FORCE_PLATFORM", "FLAGS");
      ASSERT_NE(flags, nullptr);
      EXPECT_EQ(flags->type, 1);
      EXPECT_EQ(flags->numbers, (std::vector<double>{-1, 0, 127}));
      EXPECT_EQ(flags->description, "byte values");
      EXPECT_EQ(f.Find("EVENT", "LABELS")->strings, (std::vector<std::string>{"Foot Strike", "Foot Off"}));
      EXPECT_EQ(f.Find("nope", "LABELS"), nullptr);
    }
  }
}

TEST(C3dReader, DecFloatEncodingOfAwkwardValues) {
  for (double v : {1.0, -1.0, 0.5, 3.14159, -1234.5, 1e-30, 1.5e30}) {
    C3dBuilder b;
    b.encoding = C3dBuilder::Encoding::kDec;
    b.Standard({"A"}, 1);
    b.data = {v, 0, 0, 0};
    const C3dFile f = ParseC3d(b.Build(), "dec.c3d");
    EXPECT_NEAR(f.points_m(0, 0), v * 1e-3, std::abs(v) * 1e-3 * kFloatRel) << v;
  }
}

TEST(C3dReader, UnsignedAnalogFormat) {
  C3dBuilder b;
  b.float_data = false;
  b.scale = 1;
  b.analog_channels = 1;
  b.samples_per_frame = 1;
  b.Standard({"A"}, 1);
  b.Int(2, "USED", {1});
  b.Chars(2, "FORMAT", {"UNSIGNED"}, 8);
  b.Int(2, "OFFSET", {-32768});  // 32768 as an unsigned word
  b.Float(2, "SCALE", {1});
  b.data = {0, 0, 0, 0, 65000 - 65536};  // raw word 65000
  const C3dFile f = ParseC3d(b.Build(), "unsigned.c3d");
  EXPECT_DOUBLE_EQ(f.analog(0, 0), 65000.0 - 32768.0);
}

TEST(C3dReader, PointFramesStoredUnsignedOrAsFloat) {
  C3dBuilder b;
  b.float_data = false;
  b.scale = 1;
  b.Standard({"A"}, 0);
  b.header_first = 0;
  b.header_last = 0;                 // no header range
  b.params[1].numbers = {40000 - 65536};  // POINT:FRAMES 40000 wraps to a negative int16
  b.data.assign(4 * 40000, 1.0);
  C3dFile f = ParseC3d(b.Build(), "frames.c3d");
  EXPECT_EQ(f.num_frames(), 40000);
  b.params[1] = {1, "FRAMES", 4, {}, {40000}, "", false, ""};
  f = ParseC3d(b.Build(), "frames_float.c3d");
  EXPECT_EQ(f.num_frames(), 40000);
}

TEST(C3dReader, TrialFieldsGive32BitFrameCounts) {
  C3dBuilder b;
  b.float_data = false;
  b.scale = 1;
  b.Standard({"A"}, 0);
  b.header_first = 1;
  b.header_last = 65535;  // capped
  b.params[1].numbers = {-1};
  b.Group(5, "TRIAL");
  b.Int(5, "ACTUAL_START_FIELD", {1, 0}, {2});
  b.Int(5, "ACTUAL_END_FIELD", {70000 - 65536, 1}, {2});  // 70000 = 4464 + 65536
  for (int r = 0; r < 70000; ++r) b.data.insert(b.data.end(), {static_cast<double>(r % 30000), 0, 0, 0});
  const C3dFile f = ParseC3d(b.Build(), "trial.c3d");
  EXPECT_EQ(f.num_frames(), 70000);
  EXPECT_DOUBLE_EQ(f.points_m(69999, 0), (69999 % 30000) * 1e-3);
  EXPECT_TRUE(ContainsWarning(f, "header declares 65535 frames")) << ::testing::PrintToString(f.warnings);
}

TEST(C3dReader, FileShorterThanDeclaredFollowsTheData) {
  C3dBuilder b;
  b.Standard({"A", "B"}, 10);
  for (int r = 0; r < 4; ++r) b.data.insert(b.data.end(), {1, 2, 3, 0, 4, 5, 6, 0});
  std::string bytes = b.Build();
  bytes.resize(b.data_offset + 4 * 32);  // cut right after frame 4
  const C3dFile f = ParseC3d(bytes, "short.c3d");
  EXPECT_EQ(f.num_frames(), 4);
  EXPECT_TRUE(ContainsWarning(f, "shorter than declared")) << ::testing::PrintToString(f.warnings);
  // Cut inside frame 3: only complete frames are read.
  bytes.resize(b.data_offset + 2 * 32 + 10);
  EXPECT_EQ(ParseC3d(bytes, "short.c3d").num_frames(), 2);
}

TEST(C3dReader, HeaderAndParametersThatDisagreeWarn) {
  C3dBuilder b = TwoPointFile(C3dBuilder::Encoding::kIntel, true);
  b.params[0].numbers = {5};   // POINT:USED
  b.params[3].numbers = {60};  // POINT:RATE
  b.params[7].numbers = {99};  // ANALOG:RATE
  const C3dFile f = ParseC3d(b.Build(), "disagree.c3d");
  EXPECT_EQ(f.num_points(), 2);
  EXPECT_EQ(f.point_rate_hz, 50);
  EXPECT_TRUE(ContainsWarning(f, "POINT:USED = 5"));
  EXPECT_TRUE(ContainsWarning(f, "POINT:RATE = 60"));
  EXPECT_TRUE(ContainsWarning(f, "ANALOG:RATE = 99"));
}

TEST(C3dReader, LabelAndDescriptionContinuations) {
  C3dBuilder b;
  b.Standard({"A", "B"}, 1);
  b.points = 3;
  b.Chars(1, "LABELS2", {"C"}, 4);
  b.Chars(1, "DESCRIPTIONS", {"first", "second"}, 8);
  b.Chars(1, "DESCRIPTIONS2", {"third"}, 8);
  b.data.assign(12, 0.0);
  const C3dFile f = ParseC3d(b.Build(), "labels2.c3d");
  EXPECT_EQ(f.point_labels, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_EQ(f.point_descriptions, (std::vector<std::string>{"first", "second", "third"}));
  EXPECT_FALSE(ContainsWarning(f, "LABELS"));
}

TEST(C3dReader, MissingLabelsAreNamedAndWarned) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.points = 2;
  b.data.assign(8, 0.0);
  const C3dFile f = ParseC3d(b.Build(), "labels.c3d");
  EXPECT_EQ(f.point_labels, (std::vector<std::string>{"A", "POINT2"}));
  EXPECT_TRUE(ContainsWarning(f, "1 labels for 2 points"));
}

TEST(C3dReader, RepeatedLabelsAndParametersWarn) {
  C3dBuilder b;
  b.Standard({"A", "A"}, 1);
  b.Float(1, "RATE", {25});  // a second POINT:RATE: the first wins
  b.data.assign(8, 0.0);
  const C3dFile f = ParseC3d(b.Build(), "dup.c3d");
  EXPECT_TRUE(ContainsWarning(f, "point label 'A' appears more than once"));
  EXPECT_TRUE(ContainsWarning(f, "POINT:RATE appears more than once"));
  EXPECT_EQ(f.Find("POINT", "RATE")->numbers.front(), 100);
}

TEST(C3dReader, PointUnitsAreConvertedToMetres) {
  for (const auto& [units, factor] : std::vector<std::pair<std::string, double>>{{"m", 1.0}, {"cm", 0.01}, {"mm", 1e-3}}) {
    C3dBuilder b;
    b.Standard({"A"}, 1, units);
    b.data = {2.0, 0, 0, 0};
    const C3dFile f = ParseC3d(b.Build(), "units.c3d");
    EXPECT_EQ(f.point_units, units);
    EXPECT_DOUBLE_EQ(f.points_m(0, 0), 2.0 * factor);
  }
  C3dBuilder b;
  b.Standard({"A"}, 1, "furlongs");
  b.data = {2.0, 0, 0, 0};
  const C3dFile f = ParseC3d(b.Build(), "units.c3d");
  EXPECT_TRUE(ContainsWarning(f, "'furlongs'; assuming mm"));
  EXPECT_DOUBLE_EQ(f.points_m(0, 0), 2e-3);
}

TEST(C3dReader, HeaderEventsAreMergedWithoutDuplicates) {
  C3dBuilder b = TwoPointFile(C3dBuilder::Encoding::kMips, false);
  b.header_events = {{0.02, "Foot"}, {1.25, "RHS"}};  // the first repeats an EVENT entry
  const C3dFile f = ParseC3d(b.Build(), "events.c3d");
  ASSERT_EQ(f.events.size(), 3u);
  EXPECT_EQ(f.events[1].label, "RHS");
  EXPECT_EQ(f.events[1].context, "");
  EXPECT_NEAR(f.events[1].time_s, 1.25, kEventTol_s);
}

TEST(C3dReader, UnknownProcessorIsAssumedIntel) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data = {1, 2, 3, 0};
  std::string bytes = b.Build();
  bytes[512 + 3] = 0;
  const C3dFile f = ParseC3d(bytes, "proc.c3d");
  EXPECT_TRUE(ContainsWarning(f, "unknown processor type 0"));
  EXPECT_DOUBLE_EQ(f.points_m(0, 2), 3e-3);
}

TEST(C3dReader, DataStartPastTheEndIsNamed) {
  C3dBuilder b;
  b.Standard({"A"}, 3);
  b.data_start = 40;
  b.Int(1, "DATA_START", {40});
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(b.Build().substr(0, 1536), "nodata.c3d"); },
                               {"nodata.c3d: byte 16:", "block 40", "byte 19968", "1536 bytes"}));
  C3dBuilder c;
  c.Standard({"A"}, 1);
  c.data_start = 0;
  std::string bytes = c.Build();
  bytes[16] = bytes[17] = 0;
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "start0.c3d"); }, {"start0.c3d: byte 16:", "got 0"}));
}

TEST(C3dReader, InvalidRateIsNamed) {
  for (double rate : {-50.0, kNaN}) {
    C3dBuilder b;
    b.rate = rate;
    b.Standard({"A"}, 2);
    b.params.erase(b.params.begin() + 3);  // POINT:RATE
    b.data.assign(8, 1.0);
    EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(b.Build(), "rate.c3d"); },
                                 {"rate.c3d: byte 20:", "positive frame rate", std::isnan(rate) ? "nan" : "-50"}));
  }
  // With a valid POINT:RATE the header's value is replaced, and the warning names it.
  C3dBuilder b;
  b.rate = -50;
  b.Standard({"A"}, 2);
  b.params[3].numbers = {120};
  b.data.assign(8, 1.0);
  const C3dFile f = ParseC3d(b.Build(), "rate.c3d");
  EXPECT_EQ(f.point_rate_hz, 120);
  EXPECT_TRUE(ContainsWarning(f, "frame rate is -50; using POINT:RATE = 120")) << ::testing::PrintToString(f.warnings);
}

TEST(C3dReader, AbsurdHeaderCountsStayBounded) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.points = 65535;  // the file cannot hold a single frame of this
  b.header_last = 65535;
  const C3dFile f = ParseC3d(b.Build(), "huge.c3d");
  EXPECT_EQ(f.num_frames(), 0);
  EXPECT_EQ(f.num_points(), 65535);
  EXPECT_TRUE(ContainsWarning(f, "shorter than declared"));
}

// --- Bad input: every error names the file and a byte offset ---------------------------

TEST(C3dBadInput, EmptyTruncatedAndForeign) {
  EXPECT_TRUE(ThrowsInputError([] { ParseC3d("", "empty.c3d"); }, {"empty.c3d: byte 0:", "empty file"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseC3d(std::string(100, '\x02'), "cut.c3d"); },
                               {"cut.c3d: byte 100:", "truncated header", "expected 512", "got 100"}));
  std::string text(600, 'a');
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(text, "text.c3d"); }, {"text.c3d: byte 1:", "0x50", "got 0x61"}));
  EXPECT_TRUE(ThrowsInputError([] { ReadC3d("/nonexistent/x.c3d"); }, {"/nonexistent/x.c3d"}));
}

TEST(C3dBadInput, ParameterPointer) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data.assign(4, 0.0);
  std::string bytes = b.Build();
  bytes[0] = static_cast<char>(200);
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "p200.c3d"); },
                               {"p200.c3d: byte 0:", "past the end", "block 200"}));
}

TEST(C3dBadInput, OffsetThatLoopsBack) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data.assign(4, 0.0);
  std::string bytes = b.Build();
  const std::size_t word = b.offset_words[3];
  for (int16_t offset : {int16_t(-20), int16_t(-static_cast<int>(word - b.entry_offsets[3]))}) {
    bytes[word] = static_cast<char>(offset & 0xFF);
    bytes[word + 1] = static_cast<char>((offset >> 8) & 0xFF);
    EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "loop.c3d"); },
                                 {"loop.c3d: byte " + std::to_string(word) + ":", "points back", "later byte"}));
  }
}

TEST(C3dBadInput, CorruptEntries) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data.assign(4, 0.0);
  const std::string good = b.Build();
  const std::size_t labels = b.entry_offsets.back();  // POINT:LABELS, the last entry
  const std::size_t body = b.offset_words.back() + 2;
  std::string bytes = good;
  bytes[body] = 3;  // type
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "type.c3d"); },
                               {"type.c3d: byte " + std::to_string(body) + ":", "type -1, 1, 2 or 4", "got 3"}));
  bytes = good;
  bytes[body + 1] = 9;  // dimensions
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "dims.c3d"); }, {"dims.c3d: byte", "at most 7", "got 9"}));
  bytes = good;
  bytes[body + 3] = static_cast<char>(255);  // 4 × 255 labels: runs past the section
  bytes[body + 2] = static_cast<char>(255);
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "long.c3d"); },
                               {"long.c3d: byte " + std::to_string(body + 4) + ":", "'LABELS': data", "expected 65026"}));
  bytes = good.substr(0, labels + 6);  // the file ends inside the last entry's name
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "name.c3d"); },
                               {"name.c3d: byte " + std::to_string(labels + 2) + ":", "name and offset"}));
  bytes = good;
  bytes[labels + 2] = '\x01';
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "ctrl.c3d"); },
                               {"ctrl.c3d: byte " + std::to_string(labels + 2) + ":", "printable", "\\x01"}));
  bytes = good;
  bytes[b.entry_offsets[1] + 1] = static_cast<char>(-1);  // ANALOG gets POINT's id
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(bytes, "dup.c3d"); }, {"dup.c3d: byte", "group id 1 defined twice"}));
}

TEST(C3dBadInput, AbsurdFrameCounts) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.Group(5, "TRIAL");
  b.Int(5, "ACTUAL_START_FIELD", {1, 0}, {2});
  b.Int(5, "ACTUAL_END_FIELD", {0, -32768}, {2});  // 2^31
  b.data.assign(4, 0.0);
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(b.Build(), "trial.c3d"); },
                               {"trial.c3d: byte", "absurd frame count", "2147483648"}));
  C3dBuilder c;
  c.Standard({"A"}, 1);
  c.params[1] = {1, "FRAMES", 4, {}, {3e9}, "", false, ""};
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(c.Build(), "frames.c3d"); }, {"frames.c3d: byte", "absurd POINT:FRAMES"}));
  C3dBuilder d;
  d.Standard({"A"}, 1);
  d.header_first = 10;
  d.header_last = 5;
  EXPECT_TRUE(ThrowsInputError([&] { ParseC3d(d.Build(), "neg.c3d"); },
                               {"neg.c3d: byte 8:", "negative frame count", "last frame 5", "first frame 10"}));
}

// Every prefix and many random corruptions of a valid file either parse or throw
// InputError: never crash, hang or throw anything else (the sanitizer build checks
// memory safety on the same inputs).
TEST(C3dBadInput, TruncationsAndRandomCorruptionsNeverCrash) {
  C3dBuilder b = TwoPointFile(C3dBuilder::Encoding::kDec, false);
  const std::string good = b.Build();
  int parsed = 0, refused = 0;
  auto attempt = [&](const std::string& bytes) {
    try {
      ParseC3d(bytes, "fuzz.c3d");
      ++parsed;
    } catch (const InputError&) {
      ++refused;
    }
  };
  for (std::size_t n = 0; n <= good.size(); n += 3) attempt(good.substr(0, n));
  std::mt19937 rng(12345);
  for (int i = 0; i < 3000; ++i) {
    std::string bytes = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) {
      // Mostly the header and parameters, where the structure is.
      const std::size_t at = rng() % 4 ? rng() % std::min<std::size_t>(bytes.size(), 1536) : rng() % bytes.size();
      bytes[at] = static_cast<char>(rng());
    }
    attempt(bytes);
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(refused, 0);
}

// --- The c3d.org samples: all six encodings -------------------------------------------

void ExpectSample01(const C3dFile& f, bool float_data) {
  EXPECT_EQ(f.float_data, float_data);
  EXPECT_EQ(f.point_rate_hz, 50);
  EXPECT_EQ(f.num_points(), 26);
  EXPECT_EQ(f.num_frames(), 450);
  EXPECT_EQ(f.analog_rate_hz, 200);
  EXPECT_EQ(f.analog.cols(), 16);
  EXPECT_EQ(f.analog.rows(), 1800);
  EXPECT_EQ(f.max_interpolation_gap, 10);
  EXPECT_NEAR(std::abs(f.point_scale), 0.08333, kBtkTol);
  EXPECT_EQ(f.point_units, "mm");
  EXPECT_EQ(f.point_labels[0], "RFT1");
  EXPECT_EQ(f.point_descriptions[9], "DISTAL FOOT");
  EXPECT_EQ(f.analog_labels[15], "CH16");
  EXPECT_EQ(f.analog_descriptions[2], "FORCE Z-COMP 1");
  EXPECT_NEAR(f.points_m(8, 0) * 1e3, 250.4166, kBtkTol);
  EXPECT_NEAR(f.points_m(16, 3 * 17 + 0) * 1e3, 285.0, kBtkTol);
  EXPECT_NEAR(f.points_m(16, 3 * 17 + 1) * 1e3, 222.4166, kBtkTol);
  EXPECT_NEAR(f.points_m(16, 3 * 17 + 2) * 1e3, 564.4166, kBtkTol);
  EXPECT_NEAR(f.residuals(0, 0), 1.3333, kBtkTol);
  EXPECT_NEAR(f.residuals(20, 14), 1.91667, kBtkTol);
  EXPECT_NEAR(f.analog(0, 0), -26.6599, kAnalogTol);
  EXPECT_NEAR(f.analog(1, 0), -25.8, kAnalogTol);
  ASSERT_EQ(f.events.size(), 3u);
  EXPECT_EQ(f.events[0].label, "RIC");
  EXPECT_NEAR(f.events[0].time_s, 2.72, kEventTol_s);
  EXPECT_EQ(f.events[1].label, "RHS");
  EXPECT_NEAR(f.events[1].time_s, 5.40, kEventTol_s);
  EXPECT_EQ(f.events[2].label, "RTO");
  EXPECT_NEAR(f.events[2].time_s, 7.32, kEventTol_s);
  EXPECT_TRUE(f.Find("POINT", "USED")->locked);
  EXPECT_EQ(f.Find("FORCE_PLATFORM", "CORNERS")->dims, (std::vector<int>{3, 4, 2}));
  EXPECT_TRUE(f.warnings.empty()) << ::testing::PrintToString(f.warnings);
}

// --- C3dReader: the frames of ReadC3d, a block at a time --------------------------------

// Equal values, NaN where the other is NaN: the same decoded numbers, not close ones.
template <typename M>
bool Identical(const M& a, const M& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double x = static_cast<double>(a.data()[i]), y = static_cast<double>(b.data()[i]);
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

// Reads `path` with C3dReader in blocks of `frames_per_block` and compares with ReadC3d.
void ExpectBlocksMatchWholeFile(const std::filesystem::path& path, std::size_t frames_per_block) {
  SCOPED_TRACE(::testing::Message() << path.filename().string() << ", blocks of " << frames_per_block);
  const C3dFile whole = ReadC3d(path);
  C3dReader reader(path);
  const C3dFile& h = reader.header();
  EXPECT_EQ(h.processor, whole.processor);
  EXPECT_EQ(h.float_data, whole.float_data);
  EXPECT_EQ(h.point_rate_hz, whole.point_rate_hz);
  EXPECT_EQ(h.first_frame, whole.first_frame);
  EXPECT_EQ(h.point_labels, whole.point_labels);
  EXPECT_EQ(h.warnings, whole.warnings);
  EXPECT_EQ(h.events.size(), whole.events.size());
  EXPECT_EQ(h.parameters.size(), whole.parameters.size());
  EXPECT_EQ(h.points_m.rows(), 0);
  EXPECT_EQ(h.analog.rows(), 0) << "the analog samples are skipped";
  ASSERT_EQ(reader.num_frames(), static_cast<std::size_t>(whole.num_frames()));
  for (int pass = 0; pass < 2; ++pass) {  // and again after Rewind()
    C3dFile rows;
    Eigen::Index at = 0;
    while (reader.Next(rows, frames_per_block)) {
      const Eigen::Index n = rows.points_m.rows();
      ASSERT_LE(n, static_cast<Eigen::Index>(frames_per_block));
      ASSERT_LE(at + n, whole.points_m.rows());
      EXPECT_TRUE(Identical(Eigen::MatrixXd(rows.points_m), Eigen::MatrixXd(whole.points_m.middleRows(at, n)))) << "frame " << at;
      EXPECT_TRUE(Identical(Eigen::MatrixXd(rows.residuals), Eigen::MatrixXd(whole.residuals.middleRows(at, n))));
      EXPECT_TRUE(Identical(Eigen::MatrixXi(rows.camera_masks), Eigen::MatrixXi(whole.camera_masks.middleRows(at, n))));
      at += n;
    }
    EXPECT_EQ(at, whole.points_m.rows());
    reader.Rewind();
  }
}

TEST(C3dReader, BlocksOfEveryEncodingGiveTheFramesOfTheWholeFile) {
  for (auto encoding : {C3dBuilder::Encoding::kIntel, C3dBuilder::Encoding::kDec, C3dBuilder::Encoding::kMips}) {
    for (bool float_data : {false, true}) {
      C3dBuilder b = TwoPointFile(encoding, float_data);
      const std::filesystem::path path = ScratchDir() / fmt::format("hand_{}_{}.c3d", static_cast<int>(encoding), float_data);
      WriteFileAtomic(path, b.Build());
      for (std::size_t block : {1, 2, 4096}) ExpectBlocksMatchWholeFile(path, block);
    }
  }
}

TEST(C3dReader, ParametersBeyondTheFirstBytesReadAreFound) {
  // A parameter section of more than 64 KiB: the reader's first read of the file's start
  // does not hold it, and it reads on.
  C3dFile in;
  in.point_rate_hz = 100;
  for (int p = 0; p < 2000; ++p) {
    in.point_labels.push_back(fmt::format("Marker_{:04d}", p));
    in.point_descriptions.push_back(fmt::format("description of marker {:04d}, padded", p));
  }
  in.points_m = Eigen::MatrixXd::Random(5, 3 * 2000);
  in.points_m(2, 7) = kNaN;
  const std::filesystem::path path = ScratchDir() / "big_params.c3d";
  WriteC3d(path, in);
  ExpectBlocksMatchWholeFile(path, 2);
}

TEST(C3dReader, ErrorsOfTheParametersAreReadC3ds) {
  C3dBuilder b = TwoPointFile(C3dBuilder::Encoding::kIntel, true);
  std::string bytes = b.Build();
  bytes[b.param_start + 3] = 99;  // unknown processor: a warning
  bytes[1] = 0x51;                // not a C3D: an error
  const std::filesystem::path path = ScratchDir() / "foreign.c3d";
  WriteFileAtomic(path, bytes);
  EXPECT_TRUE(ThrowsInputError([&] { C3dReader r(path); }, {"byte 1: not a C3D file: expected the key byte 0x50"}));
  WriteFileAtomic(path, bytes.substr(0, 300));
  EXPECT_TRUE(ThrowsInputError([&] { C3dReader r(path); }, {"truncated header: expected 512 bytes, got 300"}));
}

TEST(C3dReader, AFileAboveTheWholeFileLimitIsReadInBlocks) {
  // 65535 frames of one point and 10 × 1000 analog samples (40 KB a frame, 2.6 GB): two
  // frames written, the rest holes (a sparse file of zeros). ReadC3d refuses the size; the
  // reader of blocks reads the points and seeks past the analog samples.
  C3dBuilder b;
  b.analog_channels = 10;
  b.samples_per_frame = 1000;
  b.Standard({"HEEL"}, 65535);
  b.Int(2, "USED", {10});
  for (int f = 0; f < 2; ++f) {
    b.data.insert(b.data.end(), {10.0 + f, 20.0, 30.0, 0.0});
    b.data.insert(b.data.end(), 10000, 1.0);
  }
  const std::filesystem::path path = ScratchDir() / "huge.c3d";
  WriteFileAtomic(path, b.Build());
  const std::uintmax_t frame_bytes = 4 * (4 + 10000);
  std::filesystem::resize_file(path, b.data_offset + 65535 * frame_bytes);
  EXPECT_TRUE(ThrowsInputError([&] { ReadC3d(path); }, {"more than the limit of 2147483648"}));
  C3dReader reader(path);
  ASSERT_EQ(reader.num_frames(), 65535u);
  C3dFile rows;
  ASSERT_TRUE(reader.Next(rows, 3));
  ASSERT_EQ(rows.points_m.rows(), 3);
  EXPECT_DOUBLE_EQ(rows.points_m(1, 0), 11.0 * 1e-3);
  EXPECT_DOUBLE_EQ(rows.points_m(1, 2), 30.0 * 1e-3);
  EXPECT_DOUBLE_EQ(rows.points_m(2, 0), 0.0);  // a hole: zeros, residual 0 (valid)
  EXPECT_EQ(rows.residuals(2, 0), 0.0);
}

TEST(C3dSharedData, Sample01AllEncodings) {
  const auto dir = SharedData("c3d/c3d-org/sample01");
  KINEFIT_REQUIRE_SHARED(dir);
  const std::vector<std::tuple<std::string, C3dFile::Processor, bool>> files = {
      {"Eb015pi.c3d", C3dFile::Processor::kIntel, false}, {"Eb015pr.c3d", C3dFile::Processor::kIntel, true},
      {"Eb015vi.c3d", C3dFile::Processor::kDec, false},   {"Eb015vr.c3d", C3dFile::Processor::kDec, true},
      {"Eb015si.c3d", C3dFile::Processor::kMips, false},  {"Eb015sr.c3d", C3dFile::Processor::kMips, true}};
  const C3dFile reference = ReadC3d(dir / "Eb015pr.c3d");
  for (const auto& [name, processor, float_data] : files) {
    SCOPED_TRACE(name);
    const C3dFile f = ReadC3d(dir / name);
    EXPECT_EQ(f.processor, processor);
    ExpectSample01(f, float_data);
    // The six encodings hold the same trial.
    ExpectSamePoints(f, reference, kBtkTol);
    EXPECT_TRUE(f.analog.isApprox(reference.analog, kFloatRel));
    ExpectBlocksMatchWholeFile(dir / name, 100);
  }
}

TEST(C3dSharedData, Sample02AllEncodings) {
  const auto dir = SharedData("c3d/c3d-org/sample02");
  KINEFIT_REQUIRE_SHARED(dir);
  const std::vector<std::tuple<std::string, C3dFile::Processor, double>> files = {
      {"pc_int.c3d", C3dFile::Processor::kIntel, 523.5606}, {"pc_real.c3d", C3dFile::Processor::kIntel, 523.8417},
      {"DEC_INT.C3D", C3dFile::Processor::kDec, 523.8418},  {"Dec_real.c3d", C3dFile::Processor::kDec, 523.8417},
      {"sgi_int.c3d", C3dFile::Processor::kMips, 523.5606}, {"sgi_real.c3d", C3dFile::Processor::kMips, 523.8417}};
  for (const auto& [name, processor, y] : files) {
    SCOPED_TRACE(name);
    const C3dFile f = ReadC3d(dir / name);
    EXPECT_EQ(f.processor, processor);
    EXPECT_EQ(f.point_rate_hz, 50);
    EXPECT_EQ(f.num_points(), 36);
    EXPECT_EQ(f.num_frames(), 89);
    EXPECT_EQ(f.analog_rate_hz, 200);
    EXPECT_EQ(f.analog.cols(), 16);
    EXPECT_EQ(f.analog.rows(), 356);
    EXPECT_EQ(f.point_labels[3], "RSK1");
    EXPECT_NEAR(f.points_m(16, 9) * 1e3, 384.0944, kBtkTol);
    EXPECT_NEAR(f.points_m(16, 10) * 1e3, y, kBtkTol);
    EXPECT_NEAR(f.points_m(16, 11) * 1e3, 311.2683, kBtkTol);
    EXPECT_EQ(f.analog_labels[2], "FZ1");
    EXPECT_NEAR(f.analog(15, 2), 8.9280, kAnalogTol);
    EXPECT_NEAR(f.analog(39, 2), 5.952, kAnalogTol);
    EXPECT_GE(f.events.size(), 8u);
    EXPECT_EQ(f.events[0].label, "RHS");
    // sgi_*'s last parameter has a garbage offset; that is the only thing reported.
    for (const auto& w : f.warnings) EXPECT_NE(w.find("points past the parameter section"), std::string::npos) << w;
  }
}

// OpenSim's own test: walking2.c3d's markers, every 10th frame (first and last kept),
// equal std_walking2_markers.trc within relative 1e-4.
TEST(C3dSharedData, Walking2MatchesOpenSimTrc) {
  const auto c3d_path = SharedData("c3d/opensim/walking2.c3d");
  const auto trc_path = SharedData("c3d/opensim/std_walking2_markers.trc");
  KINEFIT_REQUIRE_SHARED(c3d_path);
  constexpr double kOpenSimRel = 1e-4;
  const C3dFile c3d = ReadC3d(c3d_path);
  const MarkerTable trc = ReadTrc(trc_path);
  EXPECT_EQ(c3d.point_rate_hz, 250);
  EXPECT_EQ(c3d.num_points(), 44);
  EXPECT_EQ(c3d.analog.cols(), 12);
  EXPECT_EQ(c3d.analog_rate_hz, 2000);
  EXPECT_TRUE(c3d.warnings.empty()) << ::testing::PrintToString(c3d.warnings);
  ExpectBlocksMatchWholeFile(c3d_path, 64);
  for (const char* jc : {"LHJC", "LKJC", "LAJC", "RHJC", "RKJC", "RAJC"}) EXPECT_GE(c3d.PointIndex(jc), 0) << jc;
  std::vector<int> rows;
  for (int r = 0; r < c3d.num_frames(); r += 10) rows.push_back(r);
  if (rows.back() != c3d.num_frames() - 1) rows.push_back(c3d.num_frames() - 1);
  ASSERT_EQ(static_cast<int>(rows.size()), trc.num_frames());
  int compared = 0;
  for (int m = 0; m < trc.num_markers(); ++m) {
    const int p = c3d.PointIndex(trc.marker_names[m]);
    ASSERT_GE(p, 0) << trc.marker_names[m];
    for (std::size_t i = 0; i < rows.size(); ++i) {
      EXPECT_NEAR(trc.time_s[i], rows[i] / 250.0, 1e-9);
      for (int c = 0; c < 3; ++c) {
        const double expected = trc.xyz_m(static_cast<int>(i), 3 * m + c);
        const double got = c3d.points_m(rows[i], 3 * p + c);
        if (std::isnan(expected)) {
          EXPECT_TRUE(std::isnan(got)) << trc.marker_names[m] << " row " << i;
        } else {
          ASSERT_NEAR(got, expected, kOpenSimRel * std::abs(expected)) << trc.marker_names[m] << " row " << i;
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 5000);
}

TEST(C3dSharedData, ViconNexusTrials) {
  const auto movement = SharedData("gait/pycgm-plugin-gait/Movement_trial.c3d");
  KINEFIT_REQUIRE_SHARED(movement);
  const C3dFile m = ReadC3d(movement);
  EXPECT_EQ(m.point_rate_hz, 120);
  EXPECT_EQ(m.first_frame, 695);
  EXPECT_EQ(m.num_frames(), 1017 - 695 + 1);
  EXPECT_EQ(m.num_points(), 239);
  EXPECT_GE(m.PointIndex("LASI"), 0);
  EXPECT_EQ(m.analog.cols(), 69);
  EXPECT_TRUE(m.warnings.empty()) << ::testing::PrintToString(m.warnings);
  const C3dFile s = ReadC3d(SharedData("gait/pycgm-plugin-gait/Static_trial.c3d"));
  EXPECT_EQ(s.num_frames(), 498);
  EXPECT_EQ(s.num_points(), 179);
  // Rewriting a real file keeps its points.
  const C3dFile again = ParseC3d(FormatC3d(s), "static_again.c3d");
  ExpectSamePoints(again, s, kFloatRel);
  EXPECT_EQ(again.point_labels, s.point_labels);
  EXPECT_TRUE(again.analog.isApprox(s.analog, kFloatRel));
}

TEST(C3dSharedData, DownsampledCalibrationTrialsFollowTheData) {
  const auto path = SharedData("calibration/lower-limb-functional/Test_func_lhip.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const C3dFile f = ReadC3d(path);
  EXPECT_EQ(f.point_rate_hz, 12);
  EXPECT_EQ(f.num_frames(), 489);  // TRIAL fields still describe the 120 Hz original
  EXPECT_EQ(f.num_points(), 60);
  EXPECT_TRUE(ContainsWarning(f, "TRIAL:ACTUAL_START_FIELD/END_FIELD declares 4882 frames"));
  EXPECT_FALSE(f.points_m.row(0).array().isNaN().all());
}

}  // namespace
}  // namespace kinefit::io
