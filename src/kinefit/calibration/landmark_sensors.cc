#include "kinefit/calibration/landmark_sensors.h"

#include <algorithm>

#include "kinefit/model/model_spec.h"

namespace kinefit {

namespace {
bool EverPresent(const Measurements& m, const std::string& sensor) {
  const int s = m.FindSensor(sensor);
  if (s < 0) return false;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    if (m.at(f, static_cast<std::size_t>(s)).valid()) return true;
  }
  return false;
}
}  // namespace

Model WithoutStaticOnlyLandmarks(const Model& model, const std::vector<Measurements>& exercises,
                                 const std::vector<std::string>& landmark_sensors, std::vector<std::string>* notes) {
  ModelSpec spec = ToSpec(model);
  const auto static_only = [&](const SensorSpec& s) {
    if (std::find(landmark_sensors.begin(), landmark_sensors.end(), s.name) == landmark_sensors.end()) return false;
    const bool missing = std::any_of(exercises.begin(), exercises.end(), [&](const Measurements& m) { return !EverPresent(m, s.name); });
    if (missing && notes) {
      notes->push_back("landmark '" + s.name + "' is missing from a calibration recording: used for its joint centre, "
                       "not kept as a sensor of the subject model (trials need not have it)");
    }
    return missing;
  };
  const std::size_t before = spec.sensors.size();
  spec.sensors.erase(std::remove_if(spec.sensors.begin(), spec.sensors.end(), static_only), spec.sensors.end());
  return spec.sensors.size() == before ? model : BuildModel(spec);
}

}  // namespace kinefit
