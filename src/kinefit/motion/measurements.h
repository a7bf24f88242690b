// Measured sensor data over time (method.md §3): per frame and sensor a quality value,
// a world position and/or a world orientation. Knows sensor names and kinds, not the
// Model; MapSensors() (motion/map_sensors.h) ties the two together once, before any
// per-frame work.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kinefit/common/sensor_kind.h"
#include "kinefit/math/types.h"

namespace kinefit {

struct Sample {
  double quality = 1.0;                // 0 = missing (dropout); (0, 1] = valid, weight factor
  Vec3 p_world = Vec3::Zero();         // metres; meaningful when the sensor measures position
  Mat3 R_world = Mat3::Identity();     // R_world_sensor; when it measures orientation
  bool valid() const { return quality > 0.0; }
};

// A labelled instant of the recording (a C3D event: context "Left", label "Foot Strike"),
// on the measurements' clock: what gait cycles are cut by.
struct TrialEvent {
  std::string context, label;
  double time_s = 0.0;
};

struct Measurements {
  std::vector<std::string> sensor_names;
  std::vector<SensorKind> kinds;
  std::vector<double> time_s;          // strictly increasing
  std::vector<Sample> samples;         // frame-major: samples[frame * num_sensors() + sensor]
  std::vector<TrialEvent> events;      // by time; not stored in kinefit's .tsv

  std::size_t num_frames() const { return time_s.size(); }
  std::size_t num_sensors() const { return sensor_names.size(); }
  const Sample& at(std::size_t frame, std::size_t sensor) const { return samples[frame * num_sensors() + sensor]; }
  Sample& at(std::size_t frame, std::size_t sensor) { return samples[frame * num_sensors() + sensor]; }
  int FindSensor(std::string_view name) const;  // -1 if absent
  double rate_hz() const;                       // from the mean time step; 0 with < 2 frames
  double duration_s() const { return time_s.empty() ? 0.0 : time_s.back() - time_s.front(); }
};

// The largest |coordinate| a measured position may have, metres. Beyond it a value is a
// unit or format error (a TRC coordinate of 1e12 mm), never a place a body can be. One
// bound for every format: kinefit's .tsv refuses the file, lab files lose the sample.
inline constexpr double kMaxAbsPosition_m = 1e4;

// Lab files (C3D, TRC, OpenSense) carry glitches: a sample with a non-finite or absurd
// position (beyond kMaxAbsPosition_m) or an orientation that is not a rotation becomes
// missing (quality 0), counted per sensor in `warnings`. Returns how many were dropped.
std::size_t DropImplausibleSamples(Measurements& m, std::vector<std::string>* warnings);

// kinefit's own measurement file (docs/formats.md, "measurements.tsv"). The reader
// checks everything and throws InputError "file:line: ..." on: unknown header line,
// unknown sensor or kind, missing or extra columns, bad numbers, NaN/inf, quality
// outside [0, 1], non-orthonormal rotations, non-increasing time, frames missing a
// sensor. `path` may also be a directory written by `kinefit synth` (it holds
// measurements.tsv).
Measurements ReadMeasurements(const std::filesystem::path& path);
Measurements ParseMeasurements(std::string_view text, const std::string& file);
void WriteMeasurements(const std::filesystem::path& path, const Measurements& m);  // atomic
std::string FormatMeasurements(const Measurements& m);

// Resolves a data file's measurements for a model's sensors; see motion/sensor_map.h.
std::filesystem::path MeasurementsPath(const std::filesystem::path& file_or_dir);

}  // namespace kinefit
