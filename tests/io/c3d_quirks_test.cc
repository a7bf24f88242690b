// The C3D quirks other readers (BTK, ezc3d) accept, each on a hand-made file: read as
// they are read elsewhere, with a warning that says what was assumed.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "io/c3d_builder.h"
#include "io/io_test_util.h"
#include "kinefit/io/c3d.h"

namespace kinefit::io {
namespace {

using testing::C3dBuilder;
using testing::ScratchDir;
using testing::ThrowsInputError;

bool ContainsWarning(const C3dFile& f, std::string_view fragment) {
  for (const auto& w : f.warnings) {
    if (w.find(fragment) != std::string::npos) return true;
  }
  return false;
}

// One point, `frames` frames with x = frame index (mm), and `channels` analog channels
// sampled twice per frame, analog value = 100·frame + 10·sample + channel.
C3dBuilder PointAndAnalogFile(int frames, int channels) {
  C3dBuilder b;
  b.analog_channels = channels;
  b.samples_per_frame = 2;
  b.Standard({"A"}, frames);
  b.Int(2, "USED", {static_cast<double>(channels)});
  b.Float(2, "RATE", {200});
  for (int f = 0; f < frames; ++f) {
    b.data.insert(b.data.end(), {static_cast<double>(f), 0, 0, 0});
    for (int s = 0; s < 2; ++s) {
      for (int c = 0; c < channels; ++c) b.data.push_back(100.0 * f + 10.0 * s + c);
    }
  }
  return b;
}

TEST(C3dQuirks, ParametersLongerThanTheirDeclaredBlocks) {
  C3dBuilder b;
  std::vector<std::string> labels;
  for (int i = 0; i < 150; ++i) labels.push_back("M" + std::to_string(i));  // 150 × 4 bytes: 2 blocks
  b.Standard(labels, 1);
  b.data.assign(4 * 150, 1.0);
  std::string bytes = b.Build();
  ASSERT_EQ(bytes[514], 2);
  bytes[514] = 1;  // declares one block; the labels run into the second
  const C3dFile f = ParseC3d(bytes, "long_params.c3d");
  ASSERT_EQ(f.num_points(), 150);
  EXPECT_EQ(f.point_labels[149], "M149");
  EXPECT_TRUE(ContainsWarning(f, "declares 1 blocks (up to byte 1024) but its parameters run to byte"))
      << ::testing::PrintToString(f.warnings);
}

TEST(C3dQuirks, NoParameterSectionReadsTheHeader) {
  // Block number 1 (the header itself) or 0: no parameters (PhaseSpace writes such files),
  // in each byte order (nothing names the processor: the header's consistency decides).
  for (const auto encoding : {C3dBuilder::Encoding::kIntel, C3dBuilder::Encoding::kDec, C3dBuilder::Encoding::kMips})
  for (char block : {char(1), char(0)}) {
    SCOPED_TRACE(::testing::Message() << "encoding " << static_cast<int>(encoding) << ", block " << int(block));
    C3dBuilder b;
    b.encoding = encoding;
    b.Standard({"A", "B"}, 3);
    b.rate = 480;
    b.params.clear();
    b.groups.clear();
    for (int f = 0; f < 3; ++f) b.data.insert(b.data.end(), {1.0 * f, 2, 3, 0, 4, 5, 6, -1});
    std::string bytes = b.Build();
    bytes[0] = block;
    const C3dFile f = ParseC3d(bytes, "phasespace.c3d");
    EXPECT_EQ(f.num_points(), 2);
    EXPECT_EQ(f.num_frames(), 3);
    EXPECT_FLOAT_EQ(static_cast<float>(f.point_rate_hz), 480.0f);
    EXPECT_EQ(f.point_labels, (std::vector<std::string>{"POINT1", "POINT2"}));
    EXPECT_DOUBLE_EQ(f.points_m(2, 0), 2e-3);
    EXPECT_TRUE(std::isnan(f.points_m(0, 3)));
    EXPECT_TRUE(ContainsWarning(f, "no parameters; reading points, rate and frames from the header"));
    EXPECT_EQ(static_cast<int>(f.processor), static_cast<int>(encoding == C3dBuilder::Encoding::kIntel ? C3dFile::Processor::kIntel
                                                              : encoding == C3dBuilder::Encoding::kDec  ? C3dFile::Processor::kDec
                                                                                                         : C3dFile::Processor::kMips));
  }
  // An empty parameter chain likewise.
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data = {7, 8, 9, 0};
  std::string bytes = b.Build();
  bytes[516] = 0;
  const C3dFile f = ParseC3d(bytes, "empty_chain.c3d");
  EXPECT_DOUBLE_EQ(f.points_m(0, 2), 9e-3);
  EXPECT_TRUE(ContainsWarning(f, "byte 516: the parameter section is empty"));
}

TEST(C3dQuirks, AnalogOnlyFile) {
  C3dBuilder b;
  b.analog_channels = 2;
  b.samples_per_frame = 4;
  b.header_last = 5;
  b.Group(2, "ANALOG");
  b.Int(2, "USED", {2});
  b.Chars(2, "LABELS", {"EMG1", "EMG2"}, 4);
  for (int s = 0; s < 20; ++s) b.data.insert(b.data.end(), {1.0 * s, -1.0 * s});
  const C3dFile f = ParseC3d(b.Build(), "analog_only.c3d");
  EXPECT_EQ(f.num_points(), 0);
  EXPECT_EQ(f.num_frames(), 5);
  ASSERT_EQ(f.analog.rows(), 20);
  EXPECT_DOUBLE_EQ(f.analog(19, 1), -19.0);
  EXPECT_EQ(f.analog_labels, (std::vector<std::string>{"EMG1", "EMG2"}));
  EXPECT_TRUE(ContainsWarning(f, "no POINT group"));
}

TEST(C3dQuirks, HeaderAnalogCountDisagreeingWithTheParametersFollowsTheFileSize) {
  // The data hold 2 channels × 2 samples; the header claims 6 channels' worth.
  C3dBuilder b = PointAndAnalogFile(100, 2);
  b.analog_channels = 6;
  C3dFile f = ParseC3d(b.Build(), "stale_header.c3d");
  ASSERT_EQ(f.analog.cols(), 2);
  ASSERT_EQ(f.num_frames(), 100);
  EXPECT_DOUBLE_EQ(f.points_m(99, 0), 99e-3);  // frames where they are, not 3× too close
  EXPECT_DOUBLE_EQ(f.analog(2 * 57 + 1, 1), 100.0 * 57 + 10 + 1);
  EXPECT_TRUE(ContainsWarning(f, "the header says 12 analog values per frame, ANALOG:USED × samples per frame = "
                                 "2 × 2 = 4; the file size fits 100 frames of the parameters' layout"))
      << ::testing::PrintToString(f.warnings);
  // The other way round: ANALOG:USED is stale, the header right.
  C3dBuilder c = PointAndAnalogFile(100, 3);
  c.params[6].numbers = {5};  // ANALOG:USED
  f = ParseC3d(c.Build(), "stale_used.c3d");
  ASSERT_EQ(f.analog.cols(), 3);
  EXPECT_DOUBLE_EQ(f.analog(2 * 99, 2), 100.0 * 99 + 2);
  EXPECT_TRUE(ContainsWarning(f, "fits 100 frames of the header's layout")) << ::testing::PrintToString(f.warnings);
}

TEST(C3dQuirks, FloatResidual65535IsAnInvalidPoint) {
  for (auto encoding : {C3dBuilder::Encoding::kDec, C3dBuilder::Encoding::kIntel}) {
    C3dBuilder b;
    b.encoding = encoding;
    b.Standard({"A", "NEVER"}, 2);
    b.data = {1, 2, 3, 0, 0, 0, 0, 65535, 4, 5, 6, 0, 0, 0, 0, 65535};
    const C3dFile f = ParseC3d(b.Build(), "dec_residual.c3d");
    EXPECT_DOUBLE_EQ(f.points_m(1, 2), 6e-3);
    for (int r = 0; r < 2; ++r) {
      EXPECT_TRUE(std::isnan(f.points_m(r, 3))) << r;
      EXPECT_EQ(f.residuals(r, 1), -1) << r;
    }
  }
}

TEST(C3dQuirks, EventsGroupNamedEvents) {
  C3dBuilder b;
  b.Standard({"A"}, 1);
  b.data = {1, 2, 3, 0};
  b.Group(3, "EVENTS");
  b.Int(3, "USED", {2});
  b.Chars(3, "CONTEXTS", {"Left", "Right"}, 5);
  b.Chars(3, "LABELS", {"Foot Strike", "Foot Off"}, 11);
  b.Float(3, "TIMES", {0, 1.5, 1, 2.25}, {2, 2});
  const C3dFile f = ParseC3d(b.Build(), "events.c3d");
  ASSERT_EQ(f.events.size(), 2u);
  EXPECT_EQ(f.events[0].context, "Left");
  EXPECT_EQ(f.events[0].label, "Foot Strike");
  EXPECT_DOUBLE_EQ(f.events[0].time_s, 1.5);
  EXPECT_EQ(f.events[1].label, "Foot Off");
  EXPECT_DOUBLE_EQ(f.events[1].time_s, 62.25);
}

TEST(C3dQuirks, FifoIsRefusedWithoutBlocking) {
  const auto fifo = ScratchDir() / "pipe.c3d";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(ThrowsInputError([&] { ReadC3d(fifo); }, {"pipe.c3d", "not a regular file"}));
  EXPECT_TRUE(ThrowsInputError([&] { ReadC3d(ScratchDir()); }, {"is a directory"}));
}

TEST(C3dQuirks, LargeFileOfZerosIsRejectedOnItsHeader) {
  // 1 GB of zeros as a sparse file: rejected on byte 1 without reading the rest (the
  // test would take seconds and a gigabyte of memory otherwise).
  const auto path = ScratchDir() / "zeros.c3d";
  {
    std::ofstream out(path, std::ios::binary);
    out.seekp((std::streamoff{1} << 30) - 1);
    out.put('\0');
  }
  ASSERT_EQ(std::filesystem::file_size(path), std::uintmax_t{1} << 30);
  EXPECT_TRUE(ThrowsInputError([&] { ReadC3d(path); }, {"zeros.c3d: byte 1:", "0x50", "got 0x00"}));
}

}  // namespace
}  // namespace kinefit::io
