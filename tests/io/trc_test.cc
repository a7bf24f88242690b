#include "kinefit/io/trc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/io_test_util.h"
#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/trc_reader.h"

namespace kinefit::io {
namespace {

using testing::ScratchDir;
using testing::SharedData;
using testing::ThrowsInputError;

// FormatTrc prints 12 significant digits.
constexpr double kRoundTripRel = 1e-11;
// Values in the shared files are printed with 5-9 significant digits; compare exactly
// what is printed, up to the double rounding of the mm -> m conversion.
constexpr double kParsedAbs_m = 1e-12;

bool ContainsWarning(const MarkerTable& t, std::string_view fragment) {
  for (const auto& w : t.warnings) {
    if (w.find(fragment) != std::string::npos) return true;
  }
  return false;
}

std::string Header(std::string_view rate_frames_markers_units, std::string_view names,
                   std::string_view coords) {
  return std::string("PathFileType\t4\t(X/Y/Z)\ttest.trc\n"
                     "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
                     "OrigNumFrames\n") +
         std::string(rate_frames_markers_units) + "\n" + std::string(names) + "\n" + std::string(coords) + "\n";
}

const std::string kTwoMarkers = Header("100\t100\t2\t2\tmm\t100\t1\t2", "Frame#\tTime\tA\t\t\tB\t\t",
                                       "\t\tX1\tY1\tZ1\tX2\tY2\tZ2");

// All three coordinates at frame f, columns col..col+2, are NaN.
bool Missing(const MarkerTable& t, int f, int col) { return t.xyz_m.block(f, col, 1, 3).array().isNaN().all(); }

MarkerTable SampleTable() {
  MarkerTable t;
  t.data_rate_hz = 120;
  t.camera_rate_hz = 120;
  t.orig_data_rate_hz = 120;
  t.units = "m";
  t.marker_names = {"RASI", "LASI", "R.Knee Lat"};
  const int n = 6;
  t.xyz_m.resize(n, 9);
  for (int f = 0; f < n; ++f) {
    t.frame_numbers.push_back(f + 10);
    t.time_s.push_back(f / 120.0);
    for (int c = 0; c < 9; ++c) t.xyz_m(f, c) = 0.123456789012 * (c + 1) - 0.3 * f + 1e-7 * c * f;
  }
  t.xyz_m.block<1, 3>(2, 3).setConstant(std::numeric_limits<double>::quiet_NaN());
  t.xyz_m.block<1, 3>(5, 6).setConstant(std::numeric_limits<double>::quiet_NaN());
  return t;
}

void ExpectSameMarkers(const MarkerTable& a, const MarkerTable& b, double rel) {
  ASSERT_EQ(a.marker_names, b.marker_names);
  ASSERT_EQ(a.time_s.size(), b.time_s.size());
  ASSERT_EQ(a.xyz_m.rows(), b.xyz_m.rows());
  ASSERT_EQ(a.xyz_m.cols(), b.xyz_m.cols());
  for (int f = 0; f < a.xyz_m.rows(); ++f) {
    EXPECT_NEAR(a.time_s[f], b.time_s[f], rel * std::abs(b.time_s[f]));
    for (int c = 0; c < a.xyz_m.cols(); ++c) {
      const double x = a.xyz_m(f, c), y = b.xyz_m(f, c);
      if (std::isnan(y)) {
        EXPECT_TRUE(std::isnan(x)) << f << "," << c;
      } else {
        EXPECT_NEAR(x, y, rel * std::abs(y)) << f << "," << c;
      }
    }
  }
}

TEST(Trc, RoundTripInEachUnit) {
  const MarkerTable in = SampleTable();
  for (const char* units : {"mm", "cm", "m"}) {
    const auto path = ScratchDir() / (std::string("markers_") + units + ".trc");
    WriteTrc(path, in, units);
    const MarkerTable out = ReadTrc(path);
    EXPECT_EQ(out.units, units);
    EXPECT_EQ(out.data_rate_hz, 120);
    EXPECT_EQ(out.camera_rate_hz, 120);
    EXPECT_EQ(out.frame_numbers, in.frame_numbers);
    EXPECT_TRUE(out.warnings.empty()) << ::testing::PrintToString(out.warnings);
    ExpectSameMarkers(out, in, kRoundTripRel);
    EXPECT_EQ(out.MarkerIndex("R.Knee Lat"), 2);
    EXPECT_EQ(out.MarkerIndex("nope"), -1);
  }
}

TEST(Trc, EmptyTableRoundTrips) {
  MarkerTable t;
  t.data_rate_hz = 60;
  t.marker_names = {"A"};
  t.xyz_m.resize(0, 3);
  const MarkerTable back = ParseTrc(FormatTrc(t), "empty.trc");
  EXPECT_EQ(back.marker_names, t.marker_names);
  EXPECT_EQ(back.num_frames(), 0);
}

TEST(Trc, MillimetresBecomeMetres) {
  const MarkerTable t = ParseTrc(kTwoMarkers + "1\t0\t1000\t-2000\t3.5e3\t1\t2\t3\n2\t0.01\t4\t5\t6\t7\t8\t9\n",
                                 "mm.trc");
  ASSERT_EQ(t.num_markers(), 2);
  ASSERT_EQ(t.num_frames(), 2);
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 1), -2.0);
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 2), 3.5);
  EXPECT_DOUBLE_EQ(t.xyz_m(1, 5), 0.009);
  EXPECT_EQ(t.frame_numbers, (std::vector<int>{1, 2}));
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(Trc, SpacesCrlfTrailingTabsAndMissingSpellings) {
  std::string text = kTwoMarkers + "1\t0\tnan\tNaN\tNAN\t1\t2\t3\t\t\n2\t0.01\t NaN \t  NaN\t-nan\t\t\t\t\n"
                                   "3\t0.02\t1\t2\t3\n4 0.03 1 2 3 4 5 6\n";
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const MarkerTable t = ParseTrc(crlf, "spell.trc");
  ASSERT_EQ(t.num_frames(), 4);
  EXPECT_TRUE(Missing(t, 0, 0));
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 3), 0.001);
  EXPECT_TRUE(t.xyz_m.row(1).array().isNaN().all());
  EXPECT_DOUBLE_EQ(t.xyz_m(2, 2), 0.003);
  EXPECT_TRUE(Missing(t, 2, 3));  // short row: trailing marker missing
  EXPECT_DOUBLE_EQ(t.xyz_m(3, 5), 0.006);
  EXPECT_TRUE(ContainsWarning(t, "end before the last marker"));
}

TEST(Trc, PartialMarkerIsMissingAndWarned) {
  const MarkerTable t = ParseTrc(kTwoMarkers + "1\t0\t1\t\t3\t4\t5\t6\n", "partial.trc");
  EXPECT_TRUE(Missing(t, 0, 0));
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 3), 0.004);
  EXPECT_TRUE(ContainsWarning(t, "only some of X, Y, Z"));
}

TEST(Trc, HeaderCountsThatDisagreeWarn) {
  const std::string text = Header("100\t100\t7\t5\tm\t100\t1\t7", "Frame#\tTime\tA\t\t\tB", "\t\tX1\tY1\tZ1\tX2\tY2\tZ2") +
                           "1\t0\t1\t2\t3\t4\t5\t6\n";
  const MarkerTable t = ParseTrc(text, "counts.trc");
  EXPECT_EQ(t.num_frames(), 1);
  EXPECT_EQ(t.num_markers(), 2);
  EXPECT_TRUE(ContainsWarning(t, "NumFrames=7"));
  EXPECT_TRUE(ContainsWarning(t, "NumMarkers=5"));
}

// Found by fuzz_trc: a negative first frame number made the writer emit an
// OrigDataStartFrame the reader refused.
TEST(Trc, NegativeFrameNumbersRoundTrip) {
  const MarkerTable t = ParseTrc(kTwoMarkers + "-1\t0\t1\t2\t3\n0\t0.01\t1\t2\t3\n", "neg.trc");
  EXPECT_EQ(t.frame_numbers, (std::vector<int>{-1, 0}));
  EXPECT_EQ(ParseTrc(FormatTrc(t), "again.trc").frame_numbers, t.frame_numbers);
}

TEST(Trc, RepeatedMarkerNamesWarn) {
  const std::string text = Header("100\t100\t1\t2\tm\t100\t1\t1", "Frame#\tTime\tA\t\t\tA", "") + "1\t0\t1\t2\t3\n";
  const MarkerTable t = ParseTrc(text, "dup.trc");
  EXPECT_TRUE(ContainsWarning(t, "marker name 'A' appears more than once"));
}

TEST(Trc, UnnamedMarkersFromTheCoordinateLine) {
  const std::string text = Header("100\t100\t1\t2\tm\t100\t1\t1", "Frame#\tTime\tA", "\t\tX1\tY1\tZ1\tX2\tY2\tZ2") +
                           "1\t0\t1\t2\t3\t4\t5\t6\n";
  const MarkerTable t = ParseTrc(text, "unnamed.trc");
  EXPECT_EQ(t.marker_names, (std::vector<std::string>{"A", "Unlabeled1"}));
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 5), 6.0);
}

TEST(Trc, NonNumericCellQuotesItWithLineAndMarker) {
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc(kTwoMarkers + "1\t0\t1\t2\t3\t4\tabc\t6\n", "bad.trc"); },
                               {"bad.trc:6:", "'abc'", "'B'", "Y"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc(kTwoMarkers + "x\t0\t1\t2\t3\n", "frame.trc"); },
                               {"frame.trc:6:", "'x'", "Frame#"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc(kTwoMarkers + "1\t0\t1\t2\t3\n2\tlate\t1\t2\t3\n", "time.trc"); },
                               {"time.trc:7:", "'late'", "Time"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc(kTwoMarkers + "1\t0\t1\tinf\t3\n", "inf.trc"); },
                               {"inf.trc:6:", "'inf'", "'A'"}));
}

TEST(Trc, ColumnsBeyondTheNamesAreUnlabeledMarkers) {
  // A ninth cell: a third marker with only X (so missing); a longer row names a fourth.
  const MarkerTable t = ParseTrc(kTwoMarkers + "1\t0\t1\t2\t3\t4\t5\t6\t7\n2\t0.01\t1\t2\t3\t4\t5\t6\t7\t8\t9\t10\t11\t12\n",
                                 "long.trc");
  EXPECT_EQ(t.marker_names, (std::vector<std::string>{"A", "B", "Unlabeled1", "Unlabeled2"}));
  ASSERT_EQ(t.xyz_m.cols(), 12);
  EXPECT_TRUE(Missing(t, 0, 6));
  EXPECT_TRUE(Missing(t, 0, 9));
  EXPECT_DOUBLE_EQ(t.xyz_m(1, 11), 12e-3);
  EXPECT_TRUE(ContainsWarning(t, "naming the other 2 markers Unlabeled<N>"));
}

TEST(Trc, NumMarkersZeroReadsEveryColumn) {
  // Exporters that write NumMarkers 0 and no names (seen in Motion Analysis exports).
  const std::string text = Header("100\t100\t2\t0\tmm\t100\t1\t2", "Frame#\tTime", "") +
                           "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t7\t8\t9\n";
  const MarkerTable t = ParseTrc(text, "zero.trc");
  EXPECT_EQ(t.marker_names, (std::vector<std::string>{"Unlabeled1", "Unlabeled2"}));
  EXPECT_DOUBLE_EQ(t.xyz_m(0, 5), 6e-3);
  EXPECT_DOUBLE_EQ(t.xyz_m(1, 0), 7e-3);
  EXPECT_TRUE(Missing(t, 1, 3));
  EXPECT_TRUE(ContainsWarning(t, "NumMarkers=0"));
}

TEST(Trc, UnknownUnits) {
  const std::string text = Header("100\t100\t1\t1\tinches\t100\t1\t1", "Frame#\tTime\tA", "\t\tX1\tY1\tZ1");
  EXPECT_TRUE(ThrowsInputError([&] { ParseTrc(text, "units.trc"); }, {"units.trc:3:", "'inches'", "mm"}));
  const std::string no_units = "PathFileType\t4\n DataRate\tNumFrames\n100\t1\nFrame#\tTime\tA\n";
  EXPECT_TRUE(ThrowsInputError([&] { ParseTrc(no_units, "nounits.trc"); }, {"nounits.trc:2:", "Units"}));
}

TEST(Trc, AbsurdHeaderCounts) {
  for (const char* frames : {"99999999999", "-3", "many"}) {
    const std::string text =
        Header(std::string("100\t100\t") + frames + "\t1\tmm\t100\t1\t1", "Frame#\tTime\tA", "\t\tX1\tY1\tZ1");
    EXPECT_TRUE(ThrowsInputError([&] { ParseTrc(text, "absurd.trc"); }, {"absurd.trc:3:", "NumFrames", frames}));
  }
}

TEST(Trc, AbsurdMarkerCount) {
  const std::string text = Header("100\t100\t1\t-7\tmm\t100\t1\t1", "Frame#\tTime\tA", "\t\tX1\tY1\tZ1");
  EXPECT_TRUE(ThrowsInputError([&] { ParseTrc(text, "m.trc"); }, {"m.trc:3:", "absurd NumMarkers=-7"}));
}

TEST(Trc, TruncatedOrForeignFiles) {
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc("", "empty.trc"); }, {"empty.trc:1:", "empty"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc("time\ta\n0\t1\n", "sto.trc"); }, {"sto.trc:1:", "PathFileType"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseTrc("PathFileType\t4\nDataRate\n", "short.trc"); },
                               {"short.trc:", "truncated header"}));
  EXPECT_TRUE(ThrowsInputError(
      [] { ParseTrc(Header("100\t100\t1\t1\tmm\t100\t1\t1", "Marker\tA", "X1\tY1\tZ1"), "names.trc"); },
      {"names.trc:4:", "Frame#"}));
}

TEST(Trc, WriterRefusesInconsistentTables) {
  MarkerTable t = SampleTable();
  t.xyz_m.resize(6, 8);
  EXPECT_TRUE(ThrowsInputError([&] { FormatTrc(t); }, {"6x8", "6x9"}));
  t = SampleTable();
  EXPECT_TRUE(ThrowsInputError([&] { FormatTrc(t, "ft"); }, {"'ft'"}));
  t.frame_numbers.pop_back();
  EXPECT_THROW(FormatTrc(t), InputError);
  t = SampleTable();
  t.data_rate_hz = 0;
  EXPECT_THROW(FormatTrc(t), InputError);
  t = SampleTable();
  t.marker_names[1] = "";
  EXPECT_THROW(FormatTrc(t), InputError);
}

// --- OpenSim's TRC edge cases -------------------------------------------------------

TEST(TrcSharedData, ExampleFormat) {
  const auto path = SharedData("trc/opensim-edge-cases/exampleFormat.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.units, "m");
  EXPECT_EQ(t.data_rate_hz, 100);
  EXPECT_EQ(t.marker_names, (std::vector<std::string>{"marker1", "marker2", "marker3"}));
  ASSERT_EQ(t.num_frames(), 5);
  EXPECT_TRUE(Missing(t, 0, 0));  // empty cells
  EXPECT_TRUE(Missing(t, 2, 3));  // Nan nan NAN
  EXPECT_NEAR(t.xyz_m(1, 0), -0.273, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(0, 3), -0.152, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(4, 8), -1.7, kParsedAbs_m);
  EXPECT_DOUBLE_EQ(t.time_s[4], 0.05);
}

TEST(TrcSharedData, EFormat) {
  const auto path = SharedData("trc/opensim-edge-cases/dataWithEformat.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.num_markers(), 14);
  ASSERT_EQ(t.num_frames(), 5);
  EXPECT_NEAR(t.data_rate_hz, 119.88012, 1e-9);
  EXPECT_NEAR(t.xyz_m(0, 0), -0.273, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(0, 2), -1.57, kParsedAbs_m);
  EXPECT_FALSE(t.xyz_m.array().isNaN().any());
}

TEST(TrcSharedData, NaNsOfDifferentCases) {
  const auto path = SharedData("trc/opensim-edge-cases/dataWithNaNsOfDifferentCases.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  ASSERT_EQ(t.num_markers(), 14);
  ASSERT_EQ(t.num_frames(), 5);
  const int thigh = t.MarkerIndex("thigh");
  ASSERT_EQ(thigh, 8);
  for (int f = 0; f < 5; ++f) {
    EXPECT_TRUE(Missing(t, f, 3 * thigh)) << f;
  }
  EXPECT_NEAR(t.xyz_m(0, 0), 0.175798014, kParsedAbs_m);
  EXPECT_EQ(t.xyz_m.array().isNaN().count(), 15);
}

TEST(TrcSharedData, NaNsWithSpaces) {
  const auto path = SharedData("trc/opensim-edge-cases/dataWithNaNsWithSpaces.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.num_markers(), 42);
  ASSERT_EQ(t.num_frames(), 427);
  EXPECT_TRUE(Missing(t, 0, 0));
  EXPECT_NEAR(t.xyz_m(0, 3), 1.009526917, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(426, 2), -0.482820679, kParsedAbs_m);
  EXPECT_DOUBLE_EQ(t.time_s.back(), 4.26);
  EXPECT_EQ(t.frame_numbers.back(), 427);
}

TEST(TrcSharedData, BlanksForMissingMarkers) {
  const auto path = SharedData("trc/opensim-edge-cases/dataWithBlanksForMissingMarkers.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.num_markers(), 40);
  ASSERT_EQ(t.num_frames(), 464);
  EXPECT_TRUE(t.xyz_m.row(0).array().isNaN().all());
  EXPECT_NEAR(t.xyz_m(463, 0), 1.55276050, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(463, 2), 0.63657843, kParsedAbs_m);
  EXPECT_TRUE(t.warnings.empty() || ContainsWarning(t, "end before the last marker"))
      << ::testing::PrintToString(t.warnings);
}

TEST(TrcSharedData, GaitTrialsReadAndRoundTrip) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_walk1.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.num_markers(), 41);
  EXPECT_EQ(t.num_frames(), 151);
  EXPECT_EQ(t.data_rate_hz, 60);
  EXPECT_EQ(t.marker_names.front(), "R.ASIS");
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  EXPECT_NEAR(t.xyz_m(0, 0), 0.61724762, kParsedAbs_m);
  EXPECT_NEAR(t.xyz_m(150, 2), 0.16986432, kParsedAbs_m);
  ExpectSameMarkers(ParseTrc(FormatTrc(t), "again.trc"), t, kRoundTripRel);

  const auto static_path = SharedData("gait/opensim-gait2354/subject01_static.trc");
  const MarkerTable s = ReadTrc(static_path);
  EXPECT_EQ(s.num_markers(), 49);
  EXPECT_EQ(s.num_frames(), 300);
}

TEST(TrcSharedData, OpenSimWalking2Reference) {
  const auto path = SharedData("c3d/opensim/std_walking2_markers.trc");
  KINEFIT_REQUIRE_SHARED(path);
  const MarkerTable t = ReadTrc(path);
  EXPECT_EQ(t.num_markers(), 44);  // names separated by one empty cell instead of two
  EXPECT_EQ(t.num_frames(), 126);
  EXPECT_EQ(t.marker_names.front(), "RTH1");
  EXPECT_EQ(t.marker_names.back(), "RKJC");
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

// TrcReader (trc_reader.h) reads what ParseTrc reads, in blocks of any size: the same
// rows, warnings and error lines, across line breaks that straddle its 1 MiB reads.
MarkerTable ReadInBlocks(const std::filesystem::path& path, std::size_t frames_per_block, std::vector<std::string>* warnings) {
  TrcReader reader(path);
  MarkerTable all = reader.header(), rows;
  std::vector<double> xyz;
  while (reader.Next(rows, frames_per_block)) {
    EXPECT_LE(rows.time_s.size(), frames_per_block);
    all.time_s.insert(all.time_s.end(), rows.time_s.begin(), rows.time_s.end());
    all.frame_numbers.insert(all.frame_numbers.end(), rows.frame_numbers.begin(), rows.frame_numbers.end());
    for (Eigen::Index r = 0; r < rows.xyz_m.rows(); ++r) {
      for (Eigen::Index c = 0; c < rows.xyz_m.cols(); ++c) xyz.push_back(rows.xyz_m(r, c));
    }
  }
  all.xyz_m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      xyz.data(), static_cast<Eigen::Index>(all.time_s.size()), 3 * all.num_markers());
  *warnings = reader.warnings();
  return all;
}

void ExpectSameTable(const MarkerTable& a, const MarkerTable& b) {
  EXPECT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.frame_numbers, b.frame_numbers);
  ASSERT_EQ(a.xyz_m.rows(), b.xyz_m.rows());
  ASSERT_EQ(a.xyz_m.cols(), b.xyz_m.cols());
  for (Eigen::Index r = 0; r < a.xyz_m.rows(); ++r) {
    for (Eigen::Index c = 0; c < a.xyz_m.cols(); ++c) {
      const double x = a.xyz_m(r, c), y = b.xyz_m(r, c);
      ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << r << "," << c;
    }
  }
}

TEST(TrcReader, BlocksGiveTheRowsAndWarningsOfTheWholeFile) {
  // 2,500 frames of 15 markers (~1.6 MB: line breaks fall across the reader's 1 MiB reads),
  // a missing marker, a partial one, a short row, a wrong NumFrames.
  MarkerTable t;
  t.data_rate_hz = t.camera_rate_hz = t.orig_data_rate_hz = 100.0;
  for (int m = 0; m < 15; ++m) t.marker_names.push_back("M" + std::to_string(m));
  const int n = 2500;
  t.xyz_m.resize(n, 45);
  for (int f = 0; f < n; ++f) {
    t.time_s.push_back(f / 100.0);
    for (int c = 0; c < 45; ++c) t.xyz_m(f, c) = 0.1 + 0.001 * std::sin(0.01 * f + c);
  }
  t.xyz_m.block(100, 3, 50, 3).setConstant(std::numeric_limits<double>::quiet_NaN());
  std::vector<std::string> lines;
  {
    const std::string formatted = FormatTrc(t, "mm", "test.trc");
    for (const std::string_view l : SplitEach(formatted, '\n')) lines.emplace_back(l);
  }
  lines[2].replace(lines[2].find("\t2500\t"), 6, "\t2499\t");  // NumFrames off by one
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    for (const std::string_view c : SplitEach(line, '\t')) out.emplace_back(c);
    return out;
  };
  auto join = [](const std::vector<std::string>& c) {
    std::string out;
    for (std::size_t k = 0; k < c.size(); ++k) out += (k ? "\t" : "") + c[k];
    return out;
  };
  const std::size_t first_row = 6;  // after the header's 5 lines and a blank one
  ASSERT_EQ(cells(lines[first_row])[0], "1");
  std::vector<std::string> partial = cells(lines[first_row + 1200]);
  partial[2] = "";  // marker M0 without its X
  lines[first_row + 1200] = join(partial);
  std::vector<std::string> cut = cells(lines[first_row + 2000]);
  cut.resize(20);  // ends before the last markers
  lines[first_row + 2000] = join(cut);
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  const std::filesystem::path dir = ScratchDir();
  for (const std::string eol : {"\n", "\r\n", "\r"}) {
    std::string e = "\xEF\xBB\xBF";
    for (char c : text) e += c == '\n' ? eol : std::string(1, c);
    const std::filesystem::path path = dir / "blocks.trc";
    WriteFileAtomic(path, e);
    const MarkerTable whole = ParseTrc(e, path.string());
    ASSERT_EQ(whole.num_frames(), n);
    ASSERT_FALSE(whole.warnings.empty());
    for (std::size_t block : {std::size_t(1), std::size_t(7), std::size_t(4096)}) {
      std::vector<std::string> warnings;
      const MarkerTable blocks = ReadInBlocks(path, block, &warnings);
      ExpectSameTable(blocks, whole);
      EXPECT_EQ(warnings, whole.warnings) << "block " << block;
    }
  }
}

TEST(TrcReader, ABadRowIsReportedAtItsLine) {
  const std::string text = kTwoMarkers + "1\t0.00\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\tx\t3\t4\t5\t6\n";
  const std::filesystem::path path = ScratchDir() / "bad.trc";
  WriteFileAtomic(path, text);
  std::string whole_error, block_error;
  try {
    ParseTrc(text, path.string());
  } catch (const InputError& e) {
    whole_error = e.what();
  }
  TrcReader reader(path);
  MarkerTable rows;
  try {
    while (reader.Next(rows, 1)) {}
  } catch (const InputError& e) {
    block_error = e.what();
  }
  EXPECT_NE(whole_error.find(":7:"), std::string::npos) << whole_error;
  EXPECT_EQ(block_error, whole_error);
}

TEST(TrcReader, ARowWiderThanTheNamesNeedsTheWholeFile) {
  const std::string text = kTwoMarkers + "1\t0.00\t1\t2\t3\t4\t5\t6\t7\t8\t9\n";
  const std::filesystem::path path = ScratchDir() / "wide.trc";
  WriteFileAtomic(path, text);
  EXPECT_EQ(ParseTrc(text, path.string()).num_markers(), 3);  // ReadTrc names the third
  TrcReader reader(path);
  MarkerTable rows;
  EXPECT_THROW(reader.Next(rows, 10), TrcNeedsWholeFile);
}

TEST(TrcReader, AFileAboveTheWholeFileLimitIsReadInBlocks) {
  // A valid header and then 2.5 GiB of holes (a sparse file: nothing is written): ReadTrc
  // refuses the size; the reader of blocks is not bound by it and finds the damage itself,
  // having read at most one overlong line.
  const std::string text = kTwoMarkers + "1\t0.00\t1\t2\t3\t4\t5\t6\n";
  const std::filesystem::path path = ScratchDir() / "huge.trc";
  WriteFileAtomic(path, text);
  std::filesystem::resize_file(path, (std::uintmax_t(5) << 29));
  EXPECT_TRUE(ThrowsInputError([&] { ReadTrc(path); }, {"more than the limit of 2147483648"}));
  TrcReader reader(path);
  MarkerTable rows;
  std::string error;
  try {
    while (reader.Next(rows, 4096)) {}
  } catch (const InputError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find(":7: a line longer than 64 MiB"), std::string::npos) << error;
}

}  // namespace
}  // namespace kinefit::io
