// Sensor maps: which labels of a lab file form which model sensor on which segment
// (docs/formats.md, "Sensor maps"). A map turns raw lab measurements (one sensor per
// marker, IMU or rigid-body label, in the lab's axes) into the sensors of a model: it
// renames, selects, turns the lab's axes into kinefit's world (z up), and fits virtual
// combined sensors to clusters of ≥ 3 markers (thesis 11.3). It says where a sensor sits
// on its segment only when that is known; otherwise calibration must place it.
//
//   raw = LoadMeasurements("walk.trc");                // lab_files.h
//   map = LoadSensorMap("gait2354");                   // a built-in or a YAML file
//   data = ApplySensorMap(map, raw);                   // the model's sensor names
//   model = WithSensors(model, SensorSpecsFromMap(map, model, &data));
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinefit/math/pose.h"
#include "kinefit/model/model.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// Where the sensor's data come from.
enum class MapSource {
  kMarker,     // one marker label → a position sensor
  kCluster,    // ≥ 3 marker labels → a virtual combined sensor (rigid fit, thesis 11.3)
  kImu,        // one IMU label → an orientation sensor
  kRigidBody,  // one 6-DOF rigid-body label (a combined sensor in the data) → a combined sensor
};
std::string_view ToString(MapSource s);

// What the map knows about the sensor's pose on its segment (the field `placement`).
enum class Placement {
  kGiven,        // the pose is known (measured, or from an earlier calibration): used as is
  kApproximate,  // a nominal pose on the generic model: good enough to fit a first posture,
                 // to be replaced by calibration (or by PlaceSensorsFromFrame)
  kCalibrate,    // nothing known: calibration must place the sensor
};
std::string_view ToString(Placement p);

struct SensorMapEntry {
  std::string name;                 // the model sensor's name
  std::string segment;              // the model segment it sits on
  MapSource source = MapSource::kMarker;
  std::vector<std::string> labels;  // data labels: one, or ≥ 3 for a cluster
  Placement placement = Placement::kCalibrate;
  // Unless kCalibrate: the sensor's pose in the segment frame (metres). Position sensors
  // use only p, orientation sensors only R.
  Pose X_segment_sensor;
  bool optional = false;            // labels missing from the data: skip the sensor (no error)
  int line = 0;                     // 1-based line of the entry in the map file
  SensorKind kind() const;
};

struct SensorMap {
  std::string name;
  std::string model;        // the model whose segment names the map uses (informative)
  std::string source;       // "builtin:gait2354" or the file's path, for messages
  // The lab's axes in kinefit's world: p_world = R_world_data · p_data (field `data_frame`).
  Mat3 R_world_data = Mat3::Identity();
  // The cluster layouts' reference: the mean over frames in [from_s, to_s] where all of a
  // cluster's markers are present; both empty: the first such frame.
  std::optional<double> reference_from_s, reference_to_s;
  std::vector<SensorMapEntry> sensors;

  int Find(std::string_view name) const;  // index into sensors, -1 if absent
  std::string Where(int line) const;      // "source:line" (or "source" when line is 0)
};

// Parses a map file's text; `source` names it in messages ("file:line: ..."). Throws
// InputError for: unknown keys (with close matches), a missing or repeated source key
// (exactly one of marker, markers, imu, rigid_body), clusters of fewer than 3 distinct
// markers, duplicate sensor names, names with spaces, a placement that disagrees with the
// pose given (calibrate with a position, given without one), non-rotation matrices, a
// data_frame whose up and forward axes are not perpendicular.
SensorMap ParseSensorMap(std::string_view text, const std::string& source);
// A built-in name (data/sensor-maps/NAME.yaml; see BuiltinSensorMaps) or a path.
SensorMap LoadSensorMap(const std::string& path_or_builtin);
std::vector<std::string> BuiltinSensorMaps();  // "gait2354", "opensense", "plugin-gait", ...

// The data as the map's sensors: one sensor per map entry (in map order; optional entries
// whose labels are absent are left out), times as in `raw`, positions and orientations
// turned into kinefit's world by R_world_data. Unmapped labels of `raw` are dropped.
// Cluster layouts come from `reference_trial` when given (e.g. a static trial; its own
// labels, same map), else from `raw`. A cluster frame with fewer than 3 valid markers, or
// markers on a line, has quality 0; otherwise quality is the lowest of its markers'.
// Throws InputError listing every label the map needs and the data lack (each with close
// matches), labels that appear twice in the data, and labels of the wrong kind.
Measurements ApplySensorMap(const SensorMap& map, const Measurements& raw, const Measurements* reference_trial = nullptr,
                            std::vector<std::string>* warnings = nullptr);

// The map's sensors as SensorSpecs for `model` (poses from the map; identity where the
// placement is kCalibrate), in map order. With `mapped` (the result of ApplySensorMap),
// only the sensors present there. Throws InputError "map:line: ..." for a segment the
// model lacks (with close matches).
std::vector<SensorSpec> SensorSpecsFromMap(const SensorMap& map, const Model& model,
                                           const Measurements* mapped = nullptr);

// A FIRST APPROXIMATION of sensor placement, not calibration (that is the calibration
// module's job: joint centres, segment lengths, placements from exercises). At one frame
// of `mapped`, the generic `model`'s posture is fitted to the sensors whose placement is
// given or approximate — the root by a rigid fit of its sensors, then down the tree each
// segment by a rigid fit of its sensors plus its joint centre, as the parent places it —
// and every sensor with an approximate or calibrate placement is then put where the data
// show it in its segment's fitted frame (position c = Rᵀ(p − p_seg), orientation Rᵀ S;
// thesis 6.6). That frame then fits exactly; other frames show how far the generic model
// (lengths, joint centres) is from the subject. Sensors with a given placement are kept.
struct FramePlacement {
  std::vector<SensorSpec> sensors;  // every sensor of `mapped`, in its order
  std::size_t frame = 0;            // the frame used
  double time_s = 0.0;
  std::vector<Pose> X_world_segment;      // per model segment: the fitted posture (joints closed)
  std::vector<double> segment_fit_rms_m;  // per model segment: RMS of its sensors in that posture
                                          // with the map's positions; -1: not fitted
  std::vector<std::string> notes;   // what was done, for the user
};
// `frame`: the frame to use; empty: the first frame with the most valid sensors. Throws
// InputError when the root cannot be fitted (fewer than 3 placed positions, no placed
// combined sensor) or a calibrate-only sensor sits on a segment that could not be fitted.
FramePlacement PlaceSensorsFromFrame(const Model& model, const SensorMap& map, const Measurements& mapped,
                                     std::optional<std::size_t> frame = std::nullopt);

// `model` with the map's sensors: the map's poses when every present sensor's placement
// is given, else PlaceSensorsFromFrame (its notes appended to `notes`).
Model ModelWithMapSensors(const Model& model, const SensorMap& map, const Measurements& mapped,
                          std::vector<std::string>* notes = nullptr);

}  // namespace kinefit
