#include "kinefit/motion/map_sensors.h"

#include "kinefit/common/error.h"

namespace kinefit {

namespace {

bool Serves(SensorKind data, SensorKind model) { return data == model || data == SensorKind::kCombined; }

}  // namespace

Measurements MapSensors(const Model& model, const Measurements& data, std::vector<std::string>* unknown,
                        const std::string& source) {
  const std::size_t ns = model.sensors().size();
  std::vector<int> column(ns, -1);
  for (std::size_t c = 0; c < data.num_sensors(); ++c) {
    const int s = model.FindSensor(data.sensor_names[c]);
    if (s < 0) {
      if (unknown) unknown->push_back(data.sensor_names[c]);
      continue;
    }
    const Sensor& sensor = model.sensors()[static_cast<std::size_t>(s)];
    if (!Serves(data.kinds[c], sensor.kind)) {
      throw InputError((source.empty() ? "" : source + ": ") + "sensor '" + sensor.name + "' is a " +
                       std::string(ToString(data.kinds[c])) + " sensor in the data but a " + std::string(ToString(sensor.kind)) +
                       " sensor in the model; load the model with the sensor set the data were recorded with");
    }
    column[static_cast<std::size_t>(s)] = static_cast<int>(c);
  }
  Measurements m;
  for (const Sensor& s : model.sensors()) {
    m.sensor_names.push_back(s.name);
    m.kinds.push_back(s.kind);
  }
  m.time_s = data.time_s;
  m.samples.assign(m.num_frames() * ns, Sample{0.0, Vec3::Zero(), Mat3::Identity()});
  for (std::size_t s = 0; s < ns; ++s) {
    if (column[s] < 0) continue;
    for (std::size_t f = 0; f < m.num_frames(); ++f) m.at(f, s) = data.at(f, static_cast<std::size_t>(column[s]));
  }
  return m;
}

}  // namespace kinefit
