#include "kinefit/motion/measurements.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinefit/common/error.h"
#include "kinefit/math/so3.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

Measurements Small() {
  Measurements m;
  m.sensor_names = {"P", "O", "C"};
  m.kinds = {SensorKind::kPosition, SensorKind::kOrientation, SensorKind::kCombined};
  for (int f = 0; f < 3; ++f) {
    m.time_s.push_back(0.02 * f);
    for (int s = 0; s < 3; ++s) {
      Sample x;
      x.p_world = Vec3(0.1 * f, 0.2 * s, 1.0 / 3.0);
      x.R_world = ExpSO3(Vec3(0.1 * f, -0.2 * s, 0.3));
      x.quality = (f == 1 && s == 0) ? 0.0 : 1.0;
      m.samples.push_back(x);
    }
  }
  return m;
}

TEST(Measurements, RoundTripIsExact) {
  const Measurements m = Small();
  const Measurements back = ParseMeasurements(FormatMeasurements(m), "rt.tsv");
  ASSERT_EQ(back.num_frames(), 3u);
  ASSERT_EQ(back.num_sensors(), 3u);
  EXPECT_EQ(back.kinds, m.kinds);
  for (std::size_t i = 0; i < m.samples.size(); ++i) {
    EXPECT_EQ(back.samples[i].quality, m.samples[i].quality);
    if (MeasuresPosition(m.kinds[i % 3])) EXPECT_EQ(back.samples[i].p_world, m.samples[i].p_world);
    if (MeasuresOrientation(m.kinds[i % 3])) EXPECT_LT((back.samples[i].R_world - m.samples[i].R_world).norm(), 1e-15);
  }
  EXPECT_NEAR(back.rate_hz(), 50.0, 1e-9);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseMeasurements(text, "m.tsv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

const std::string kHead = "kinefit_measurements 1\nsensor P position\nsensor O orientation\nendheader\ntime\tsensor\tquality\n";
const std::string kRot = "\t1\t0\t0\t0\t1\t0\t0\t0\t1";

TEST(Measurements, ErrorsNameFileAndLine) {
  EXPECT_THAT(ErrorOf(""), HasSubstr("m.tsv: empty file"));
  EXPECT_THAT(ErrorOf("hello\n"), HasSubstr("m.tsv:1: not a kinefit measurement file"));
  EXPECT_THAT(ErrorOf("kinefit_measurements 1\nsensor P laser\n"), HasSubstr("m.tsv:2: unknown sensor kind 'laser'"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\t0\t0\n0\tO\t1" + kRot + "\n0.1\tP\t1\t0\tx\t0\n"),
              HasSubstr("m.tsv:8: field 5 is not a number: 'x'"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\t0\n"), HasSubstr("m.tsv:6: sensor 'P' (position) needs 6 fields"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\tnan\t0\n"), HasSubstr("m.tsv:6: field 5 is nan"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1.5\t0\t0\t0\n"), HasSubstr("m.tsv:6: quality 1.5 is outside [0, 1]"));
  EXPECT_THAT(ErrorOf(kHead + "0\tO\t1\t1\t0\t0\t0\t2\t0\t0\t0\t1\n"), HasSubstr("m.tsv:6: the orientation of sensor 'O' is not a rotation"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\t0\t0\n0\tO\t1" + kRot + "\n0\tP\t1\t0\t0\t0\n"),
              HasSubstr("m.tsv:8: time 0 does not increase"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\t0\t0\n0.1\tO\t1" + kRot + "\n"), HasSubstr("m.tsv:7: time 0.1 starts a new frame"));
  EXPECT_THAT(ErrorOf(kHead + "0\tP\t1\t0\t0\t0\n"), HasSubstr("last frame is incomplete"));
  EXPECT_THAT(ErrorOf(kHead + "0\tQ\t1\t0\t0\t0\n"), HasSubstr("m.tsv:6: sensor 'Q' is not declared"));
  EXPECT_THAT(ErrorOf("kinefit_measurements 1\nsensor P position\n"), HasSubstr("no 'endheader'"));
}

}  // namespace
}  // namespace kinefit
