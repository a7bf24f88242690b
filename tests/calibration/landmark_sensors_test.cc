// calibration/landmark_sensors.h: markers placed only for the static trial leave the
// subject model; landmarks the trials also carry, and every other sensor, stay.
#include "kinefit/calibration/landmark_sensors.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "kinefit/model/model_file.h"

namespace kinefit {
namespace {

// Two frames of every sensor of `model`, valid except `absent` (quality 0 throughout).
Measurements Recording(const Model& model, const std::vector<std::string>& absent) {
  Measurements m;
  for (const Sensor& s : model.sensors()) {
    m.sensor_names.push_back(s.name);
    m.kinds.push_back(s.kind);
  }
  m.time_s = {0.0, 0.01};
  for (std::size_t f = 0; f < 2; ++f) {
    for (const Sensor& s : model.sensors()) {
      Sample x;
      x.quality = std::find(absent.begin(), absent.end(), s.name) == absent.end() ? 1.0 : 0.0;
      m.samples.push_back(x);
    }
  }
  return m;
}

TEST(LandmarkSensors, StaticOnlyLandmarksLeaveTheModel) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  // LFoot1 is a landmark missing from the second recording, LFoot2 a landmark in both,
  // LThigh1 no landmark but missing from the second.
  const std::vector<Measurements> exercises{Recording(model, {}), Recording(model, {"LFoot1", "LThigh1"})};
  std::vector<std::string> notes;
  const Model out = WithoutStaticOnlyLandmarks(model, exercises, {"LFoot1", "LFoot2"}, &notes);
  EXPECT_EQ(out.sensors().size(), model.sensors().size() - 1);
  EXPECT_LT(out.FindSensor("LFoot1"), 0);
  EXPECT_GE(out.FindSensor("LFoot2"), 0);
  EXPECT_GE(out.FindSensor("LThigh1"), 0);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_THAT(notes[0], ::testing::HasSubstr("landmark 'LFoot1' is missing from a calibration recording"));
  // Nothing to drop: the same model.
  notes.clear();
  EXPECT_EQ(WithoutStaticOnlyLandmarks(model, {Recording(model, {})}, {"LFoot1"}, &notes).sensors().size(), model.sensors().size());
  EXPECT_TRUE(notes.empty());
}

}  // namespace
}  // namespace kinefit
