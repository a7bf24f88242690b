#include "kinefit/io/sto.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/io_test_util.h"

namespace kinefit::io {
namespace {

using testing::ScratchDir;
using testing::SharedData;
using testing::ThrowsInputError;
using testing::WriteScratch;

// FormatSto prints 12 significant digits: round trips are exact to ~5e-13 relative.
constexpr double kRoundTripRel = 1e-11;

bool ContainsWarning(const NumericTable& t, std::string_view fragment) {
  for (const auto& w : t.warnings) {
    if (w.find(fragment) != std::string::npos) return true;
  }
  return false;
}

NumericTable SampleTable() {
  NumericTable t;
  t.name = "truth";
  t.in_degrees = true;
  t.header = {{"version", "1"}, {"DataType", "double"}, {"DataRate", "100"}};
  t.comments = {"Units are S.I. units (second, meters, Newtons, ...)"};
  t.labels = {"pelvis_tilt", "knee_angle_r", "tiny", "huge"};
  const int n = 7;
  for (int i = 0; i < n; ++i) t.time_s.push_back(0.4 + i / 60.0);
  t.values.resize(n, 4);
  for (int i = 0; i < n; ++i) {
    t.values(i, 0) = std::sin(i * 0.37) * 20.0;
    t.values(i, 1) = -55.123456789012 + i;
    t.values(i, 2) = 1.234567890123e-17 * (i + 1);
    t.values(i, 3) = -9.87654321098e+15 * (i + 1);
  }
  return t;
}

TEST(Sto, RoundTrip) {
  const NumericTable in = SampleTable();
  const auto path = ScratchDir() / "out" / "truth.sto";
  WriteSto(path, in);
  const NumericTable out = ReadSto(path);
  EXPECT_EQ(out.name, in.name);
  EXPECT_EQ(out.in_degrees, in.in_degrees);
  EXPECT_EQ(out.header, in.header);
  EXPECT_EQ(out.comments, in.comments);
  EXPECT_EQ(out.labels, in.labels);
  EXPECT_TRUE(out.warnings.empty()) << out.warnings.front();
  ASSERT_EQ(out.time_s.size(), in.time_s.size());
  ASSERT_EQ(out.values.rows(), in.values.rows());
  ASSERT_EQ(out.values.cols(), in.values.cols());
  for (std::size_t i = 0; i < in.time_s.size(); ++i) {
    EXPECT_NEAR(out.time_s[i], in.time_s[i], kRoundTripRel * std::abs(in.time_s[i]));
    for (int c = 0; c < in.values.cols(); ++c) {
      const double v = in.values(static_cast<int>(i), c);
      EXPECT_NEAR(out.values(static_cast<int>(i), c), v, kRoundTripRel * std::abs(v)) << i << "," << c;
    }
  }
  EXPECT_EQ(out.Column("knee_angle_r"), 1);
  EXPECT_EQ(out.Column("time"), -1);
  EXPECT_EQ(out.Column("absent"), -1);
  ASSERT_NE(out.HeaderValue("DataRate"), nullptr);
  EXPECT_EQ(*out.HeaderValue("DataRate"), "100");
  // Writing what was read gives the same text.
  EXPECT_EQ(FormatSto(out), FormatSto(in));
}

TEST(Sto, FormatHasOpenSimHeader) {
  const std::string text = FormatSto(SampleTable());
  EXPECT_EQ(text.rfind("truth\nversion=1\nnRows=7\nnColumns=5\ninDegrees=yes\n", 0), 0u) << text;
  EXPECT_NE(text.find("endheader\ntime\tpelvis_tilt\tknee_angle_r\ttiny\thuge\n"), std::string::npos);
}

TEST(Sto, EmptyTableRoundTrips) {
  NumericTable t;
  t.name = "empty";
  t.labels = {"a"};
  t.values.resize(0, 1);
  const NumericTable back = ParseSto(FormatSto(t), "empty.sto");
  EXPECT_EQ(back.labels, t.labels);
  EXPECT_EQ(back.time_s.size(), 0u);
  EXPECT_EQ(back.values.cols(), 1);
}

TEST(Sto, SpacesCrlfAndBlankLines) {
  const std::string text =
      "walk\r\nversion=1\r\nnRows=2\r\nnColumns=3\r\ninDegrees=no\r\n\r\nendheader\r\n"
      "time   a    b\r\n  0.0   1.5  -2e-3 \r\n\r\n  0.01\t2.5\t+3\r\n\r\n";
  const NumericTable t = ParseSto(text, "walk.sto");
  EXPECT_EQ(t.name, "walk");
  EXPECT_FALSE(t.in_degrees);
  ASSERT_EQ(t.labels, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(t.time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(t.time_s[1], 0.01);
  EXPECT_DOUBLE_EQ(t.values(0, 1), -2e-3);
  EXPECT_DOUBLE_EQ(t.values(1, 1), 3.0);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Sto, TabSeparatedLabelsMayHoldSpaces) {
  const NumericTable t = ParseSto("x\nendheader\ntime\tleft knee\tright knee\t\n0\t1\t2\n", "x.sto");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"left knee", "right knee"}));
}

// Found by fuzz_sto: a label ending in a vertical tab changed after a round trip.
TEST(Sto, SpaceSeparatedLabelsAreTrimmedLikeTabSeparatedOnes) {
  const NumericTable t = ParseSto("time q1 a\v \v b\n0 1 2 3\n", "vt.mot");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"q1", "a", "b"}));
  EXPECT_EQ(ParseSto(FormatSto(t), "again.sto").labels, t.labels);
}

TEST(Sto, RepeatedLabelsWarn) {
  const NumericTable t = ParseSto("time\ta\tb\ta\n0\t1\t2\t3\n", "dup.sto");
  EXPECT_TRUE(ContainsWarning(t, "column label 'a' appears more than once"));
  EXPECT_EQ(t.Column("a"), 0);
}

TEST(Sto, HeaderCountsThatDisagreeWarn) {
  const NumericTable t =
      ParseSto("x\nnRows=5\nnColumns=9\nendheader\ntime\ta\n0\t1\n1\t2\n2\t3\n", "counts.sto");
  EXPECT_EQ(t.time_s.size(), 3u);
  EXPECT_TRUE(ContainsWarning(t, "nRows=5")) << ::testing::PrintToString(t.warnings);
  EXPECT_TRUE(ContainsWarning(t, "nColumns=9"));
}

TEST(Sto, AbsurdHeaderCountIsOnlyAWarning) {
  const NumericTable t = ParseSto("x\nnRows=99999999999999\nendheader\ntime\ta\n0\t1\n", "absurd.sto");
  EXPECT_EQ(t.time_s.size(), 1u);
  EXPECT_TRUE(ContainsWarning(t, "nRows=99999999999999"));
}

TEST(Sto, HeaderlessVariant) {
  const NumericTable t = ParseSto("time q1 q2\n0 1 2\n0.5 3 4\n", "old.mot");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"q1", "q2"}));
  EXPECT_EQ(t.time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(t.values(1, 0), 3.0);
}

TEST(Sto, OpenSenseHeaderWithoutNameLine) {
  const NumericTable t = ParseSto("DataRate=100.000000\nDataType=double\nversion=3\nendheader\ntime\ta\n0\t1\n",
                                  "noname.sto");
  EXPECT_EQ(t.name, "");
  ASSERT_EQ(t.header.size(), 3u);
  EXPECT_EQ(t.header[0], (std::pair<std::string, std::string>{"DataRate", "100.000000"}));
  // The writer keeps the file's version instead of adding version=1.
  const std::string text = FormatSto(t);
  EXPECT_EQ(text.find("version=1"), std::string::npos);
  EXPECT_NE(text.find("version=3"), std::string::npos);
}

TEST(Sto, BadNumberNamesTokenColumnAndLine) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\tb\n0\t1\t2\n1\t1\t2.5x\n", "bad.sto"); },
                               {"bad.sto:5:", "'2.5x'", "'b'"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\nzero\t1\n", "badtime.sto"); },
                               {"badtime.sto:4:", "'zero'", "'time'"}));
}

TEST(Sto, WrongColumnCountSaysExpectedAndGot) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\tb\n0\t1\t2\n1\t1\n", "short.sto"); },
                               {"short.sto:5:", "expected 3", "got 2"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\n0\t1\t2\n", "long.sto"); },
                               {"long.sto:4:", "expected 2", "got 3"}));
}

TEST(Sto, NonMonotonicTime) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\n0\t1\n0.2\t1\n0.1\t1\n", "t.sto"); },
                               {"t.sto:6:", "non-monotonic time", "0.1", "0.2"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\ntime\ta\n0\t1\n0\t1\n", "dup.sto"); },
                               {"dup.sto:5:", "non-monotonic"}));
}

TEST(Sto, NonFiniteValues) {
  for (const char* token : {"nan", "NaN", "inf", "-inf", "Infinity"}) {
    const std::string text = std::string("x\nendheader\ntime\ta\tknee\n0\t1\t") + token + "\n";
    EXPECT_TRUE(ThrowsInputError([&] { ParseSto(text, "nan.sto"); },
                                 {"nan.sto:4:", "non-finite", token, "'knee'"}));
  }
}

TEST(Sto, MissingEndheader) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nnRows=1\ntime\ta\n0\t1\n", "noend.sto"); },
                               {"noend.sto:3:", "endheader"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nnRows=1\n", "noend2.sto"); }, {"noend2.sto:2:", "endheader"}));
}

TEST(Sto, MissingTimeColumn) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\nt\ta\n0\t1\n", "notime.sto"); },
                               {"notime.sto:3:", "'time'", "'t'"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\nendheader\n\n", "nolabels.sto"); },
                               {"nolabels.sto:2:", "'time'"}));
}

TEST(Sto, OtherBadInput) {
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("", "empty.sto"); }, {"empty.sto:1:", "empty"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseSto("x\ninDegrees=maybe\nendheader\ntime\n", "deg.sto"); },
                               {"deg.sto:2:", "inDegrees=maybe"}));
  EXPECT_TRUE(ThrowsInputError([] { ReadSto("/nonexistent/kinefit.sto"); }, {"/nonexistent/kinefit.sto"}));
}

TEST(Sto, WriterRefusesWhatTheReaderWouldRefuse) {
  NumericTable t = SampleTable();
  t.values(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(ThrowsInputError([&] { FormatSto(t); }, {"knee_angle_r"}));
  t = SampleTable();
  t.values.resize(3, 4);
  EXPECT_TRUE(ThrowsInputError([&] { FormatSto(t); }, {"3x4", "7x4"}));
  t = SampleTable();
  t.labels[0] = "with\ttab";
  EXPECT_THROW(FormatSto(t), InputError);
  t = SampleTable();
  t.time_s[3] = t.time_s[2];
  EXPECT_THROW(FormatSto(t), InputError);
  // A failed write leaves no file behind.
  const auto path = ScratchDir() / "never.sto";
  EXPECT_THROW(WriteSto(path, t), InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(StoSharedData, OpenSimIkResultMot) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_walk1_ik.mot");
  KINEFIT_REQUIRE_SHARED(path);
  const NumericTable t = ReadSto(path);
  EXPECT_EQ(t.name, "Coordinates");
  EXPECT_TRUE(t.in_degrees);
  EXPECT_EQ(t.labels.size(), 23u);
  EXPECT_EQ(t.time_s.size(), 73u);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  EXPECT_EQ(t.labels.front(), "pelvis_tilt");
  EXPECT_GE(t.Column("knee_angle_r"), 0);
  EXPECT_DOUBLE_EQ(t.time_s.front(), 0.4);
  EXPECT_NEAR(t.time_s.back(), 1.6, 1e-9);
  EXPECT_DOUBLE_EQ(t.values(0, 0), 4.84455933);
  EXPECT_DOUBLE_EQ(t.values(0, t.Column("knee_angle_r")), -54.91982332);
  ASSERT_EQ(t.comments.size(), 2u);
  EXPECT_EQ(t.comments[1], "Angles are in degrees.");
  // Round trip through the writer.
  const NumericTable back = ParseSto(FormatSto(t), "again.mot");
  EXPECT_EQ(back.labels, t.labels);
  EXPECT_TRUE(back.values.isApprox(t.values, kRoundTripRel));
}

}  // namespace
}  // namespace kinefit::io
