#include "kinefit/motion/sensor_map.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/common/yaml_errors.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/builtin_data.h"

namespace kinefit {

std::string_view ToString(MapSource s) {
  switch (s) {
    case MapSource::kMarker: return "marker";
    case MapSource::kCluster: return "markers";
    case MapSource::kImu: return "imu";
    case MapSource::kRigidBody: return "rigid_body";
  }
  return "?";
}

std::string_view ToString(Placement p) {
  switch (p) {
    case Placement::kGiven: return "given";
    case Placement::kApproximate: return "approximate";
    case Placement::kCalibrate: return "calibrate";
  }
  return "?";
}

SensorKind SensorMapEntry::kind() const {
  switch (source) {
    case MapSource::kMarker: return SensorKind::kPosition;
    case MapSource::kImu: return SensorKind::kOrientation;
    case MapSource::kCluster:
    case MapSource::kRigidBody: return SensorKind::kCombined;
  }
  return SensorKind::kPosition;
}

int SensorMap::Find(std::string_view name) const {
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    if (sensors[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::string SensorMap::Where(int line) const { return line > 0 ? source + ":" + std::to_string(line) : source; }

namespace {

constexpr double kRotationTolerance = 1e-6;
// Below this spread off the line through the first two markers (m) a cluster has no
// defined rotation about that line; real clusters span several centimetres.
constexpr double kClusterMinSpread_m = 0.005;
// FitRigid's collinearity test for cluster and posture fits (m).
constexpr double kFitCollinear_m = 1e-3;
const char* kMagic = "kinefit_sensor_map";

struct Ctx {
  std::string source;
  int Line(const YAML::Node& n) const { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& msg) const {
    throw InputError::AtLine(source, Line(n), msg);
  }
  std::string Scalar(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, what + " must be a single value");
    return n.as<std::string>();
  }
  double Number(const YAML::Node& n, const std::string& what) const {
    const auto v = ParseDouble(Scalar(n, what));
    if (!v || !std::isfinite(*v)) Fail(n, what + " must be a finite number, got '" + n.as<std::string>() + "'");
    return *v;
  }
  Vec3 Vector(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 3) Fail(n, what + " must be a list of 3 numbers, e.g. [0.1, 0, -0.2]");
    return {Number(n[0], what), Number(n[1], what), Number(n[2], what)};
  }
  // `rotation` (3 rows) or `bryant_deg` (1-2-3 angles) in `map`; nullopt when neither.
  std::optional<Mat3> Rotation(const YAML::Node& map, const std::string& what) const {
    const YAML::Node rows = map["rotation"], bryant = map["bryant_deg"];
    if (rows && bryant) Fail(map, what + ": give either rotation or bryant_deg, not both");
    if (bryant) return MatrixFromBryant123(Vector(bryant, what + " bryant_deg") * kRadPerDeg);
    if (!rows) return std::nullopt;
    if (!rows.IsSequence() || rows.size() != 3) Fail(rows, what + " rotation must be 3 rows of 3 numbers");
    Mat3 R;
    for (int i = 0; i < 3; ++i) R.row(i) = Vector(rows[i], what + " rotation row").transpose();
    if (!IsRotation(R, kRotationTolerance)) {
      Fail(rows, what + " rotation is not a rotation matrix (|RᵀR − I| > 1e-6 or det < 0)");
    }
    return R;
  }
  void CheckKeys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& what) const {
    if (!map.IsMap()) Fail(map, what + " must be a mapping (key: value)");
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      const auto close = CloseMatches(key, allowed);
      Fail(kv.first, what + ": unknown key '" + key + "'" +
                         (close.empty() ? "; allowed: " + Join(allowed) : "; did you mean " + Join(close, " or ") + "?"));
    }
  }
};

// "+y", "y", "-z" → the data axis as a unit vector.
Vec3 ParseAxis(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  std::string s = ctx.Scalar(n, what);
  double sign = 1.0;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    sign = s[0] == '-' ? -1.0 : 1.0;
    s = s.substr(1);
  }
  if (s == "x" || s == "X") return sign * Vec3::UnitX();
  if (s == "y" || s == "Y") return sign * Vec3::UnitY();
  if (s == "z" || s == "Z") return sign * Vec3::UnitZ();
  ctx.Fail(n, what + " must be one of +x, -x, +y, -y, +z, -z, got '" + n.as<std::string>() + "'");
}

// R_world_data from `data_frame`: the data's up axis becomes world +z; with `forward`,
// the data's forward axis becomes world +y (the model's forward 2-axis in its reference
// posture); without, the smallest rotation that brings up to +z.
Mat3 ParseDataFrame(const Ctx& ctx, const YAML::Node& n) {
  ctx.CheckKeys(n, {"up", "forward", "rotation", "bryant_deg"}, "data_frame");
  const auto R = ctx.Rotation(n, "data_frame");
  if (R && (n["up"] || n["forward"])) ctx.Fail(n, "data_frame: give either up/forward or a rotation, not both");
  if (R) return *R;
  if (!n["up"]) {
    if (n["forward"]) ctx.Fail(n, "data_frame: forward needs up");
    return Mat3::Identity();
  }
  const Vec3 up = ParseAxis(ctx, n["up"], "data_frame up");
  if (n["forward"]) {
    const Vec3 fwd = ParseAxis(ctx, n["forward"], "data_frame forward");
    if (std::abs(fwd.dot(up)) > 0.5) ctx.Fail(n["forward"], "data_frame: forward must be perpendicular to up");
    Mat3 world_axes_in_data;  // rows: world x, y, z in data coordinates
    world_axes_in_data.row(0) = fwd.cross(up).transpose();
    world_axes_in_data.row(1) = fwd.transpose();
    world_axes_in_data.row(2) = up.transpose();
    return world_axes_in_data;
  }
  const Vec3 axis = up.cross(Vec3::UnitZ());
  if (axis.norm() < 1e-12) return up.z() > 0 ? Mat3::Identity() : AxisRotation(0, M_PI);
  return ExpSO3(axis.normalized() * std::acos(std::clamp(up.z(), -1.0, 1.0)));
}

bool HasSpace(std::string_view s) {
  return std::any_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; });
}

SensorMapEntry ParseEntry(const Ctx& ctx, const YAML::Node& n) {
  ctx.CheckKeys(n, {"name", "segment", "marker", "markers", "imu", "rigid_body", "placement", "position", "rotation",
                    "bryant_deg", "optional"},
                "sensor");
  SensorMapEntry e;
  e.line = ctx.Line(n);
  int sources = 0;
  for (const char* key : {"marker", "markers", "imu", "rigid_body"}) sources += n[key] ? 1 : 0;
  if (sources != 1) {
    ctx.Fail(n, fmt::format("sensor: give exactly one of marker (a position sensor), markers (≥ 3 markers, a virtual "
                            "combined sensor), imu (an orientation sensor) or rigid_body (a combined sensor); got {}",
                            sources));
  }
  if (n["markers"]) {
    e.source = MapSource::kCluster;
    const YAML::Node list = n["markers"];
    if (!list.IsSequence()) ctx.Fail(list, "sensor: markers must be a list of labels, e.g. [A, B, C]");
    for (const auto& m : list) e.labels.push_back(ctx.Scalar(m, "a marker label"));
    std::set<std::string> distinct(e.labels.begin(), e.labels.end());
    if (distinct.size() != e.labels.size()) ctx.Fail(list, "sensor: markers lists a label twice");
    if (e.labels.size() < 3) {
      ctx.Fail(list, fmt::format("sensor: a virtual combined sensor needs at least 3 markers (thesis 11.3), got {}",
                                 e.labels.size()));
    }
  } else {
    const char* key = n["marker"] ? "marker" : n["imu"] ? "imu" : "rigid_body";
    e.source = n["marker"] ? MapSource::kMarker : n["imu"] ? MapSource::kImu : MapSource::kRigidBody;
    e.labels = {ctx.Scalar(n[key], std::string("sensor ") + key)};
    if (e.labels[0].empty()) ctx.Fail(n[key], std::string("sensor: empty ") + key + " label");
  }
  if (n["name"]) {
    e.name = ctx.Scalar(n["name"], "sensor name");
  } else if (e.source == MapSource::kCluster) {
    ctx.Fail(n, "sensor: a cluster (markers) needs a name");
  } else {
    e.name = e.labels[0];
  }
  if (e.name.empty() || HasSpace(e.name)) {
    ctx.Fail(n, "sensor name '" + e.name + "' must be non-empty and without spaces (measurement files are "
                "whitespace-separated); give one with name:");
  }
  const std::string what = "sensor '" + e.name + "'";
  if (!n["segment"]) ctx.Fail(n, what + ": missing 'segment' (the model segment it sits on)");
  e.segment = ctx.Scalar(n["segment"], what + " segment");
  if (n["optional"]) {
    const std::string v = ctx.Scalar(n["optional"], what + " optional");
    if (v != "true" && v != "false") ctx.Fail(n["optional"], what + ": optional must be true or false, got '" + v + "'");
    e.optional = v == "true";
  }

  const bool has_position = static_cast<bool>(n["position"]);
  const auto R = ctx.Rotation(n, what);
  if (has_position) e.X_segment_sensor.p = ctx.Vector(n["position"], what + " position");
  if (R) e.X_segment_sensor.R = *R;
  const SensorKind kind = e.kind();
  if (kind == SensorKind::kPosition && R) ctx.Fail(n, what + ": a marker is a position sensor; it has no rotation");
  if (kind == SensorKind::kOrientation && has_position) {
    ctx.Fail(n["position"], what + ": an IMU is an orientation sensor; its position on the segment is not used");
  }
  const bool has_pose = has_position || R.has_value();
  if (n["placement"]) {
    const std::string p = ctx.Scalar(n["placement"], what + " placement");
    if (p == "given") e.placement = Placement::kGiven;
    else if (p == "approximate") e.placement = Placement::kApproximate;
    else if (p == "calibrate") e.placement = Placement::kCalibrate;
    else ctx.Fail(n["placement"], what + ": placement must be given, approximate or calibrate, got '" + p + "'");
  } else {
    e.placement = has_pose ? Placement::kGiven : Placement::kCalibrate;
  }
  if (e.placement == Placement::kCalibrate && has_pose) {
    ctx.Fail(n, what + ": placement is calibrate, but a pose is given; say placement: given (or approximate), or drop the pose");
  }
  if (e.placement != Placement::kCalibrate) {
    const bool needs_p = MeasuresPosition(kind), needs_R = MeasuresOrientation(kind);
    if ((needs_p && !has_position) || (needs_R && !R)) {
      ctx.Fail(n, fmt::format("{}: placement {} needs {} in the segment frame", what, ToString(e.placement),
                              needs_p && needs_R ? "a position and a rotation (or bryant_deg)"
                              : needs_p          ? "a position [x, y, z] (metres)"
                                                 : "a rotation (or bryant_deg)"));
    }
  }
  return e;
}

SensorMap ParseMap(std::string_view text, const std::string& source) {
  const Ctx ctx{source};
  // const: operator[] on a non-const node may add the key it looks up.
  const YAML::Node root = [&] {
    try {
      return YAML::Load(std::string(text));
    } catch (const YAML::ParserException& e) {
      throw InputError::AtLine(source, e.mark.line + 1, "YAML syntax error: " + e.msg);
    }
  }();
  if (!root || root.IsNull()) throw InputError::InFile(source, "the sensor map is empty");
  ctx.CheckKeys(root, {kMagic, "name", "model", "description", "data_frame", "cluster_reference", "sensors"},
                "sensor map");
  if (!root[kMagic]) ctx.Fail(root, std::string("not a kinefit sensor map: expected '") + kMagic + ": 1'");
  if (ctx.Scalar(root[kMagic], kMagic) != "1") ctx.Fail(root[kMagic], "unsupported sensor map version (expected 1)");
  SensorMap map;
  map.source = source;
  map.name = root["name"] ? ctx.Scalar(root["name"], "name") : std::filesystem::path(source).stem().string();
  if (root["model"]) map.model = ctx.Scalar(root["model"], "model");
  if (root["description"]) ctx.Scalar(root["description"], "description");
  if (root["data_frame"]) map.R_world_data = ParseDataFrame(ctx, root["data_frame"]);
  if (const YAML::Node ref = root["cluster_reference"]) {
    if (ref.IsScalar()) {
      if (ref.as<std::string>() != "first_complete") {
        ctx.Fail(ref, "cluster_reference must be first_complete or {from_s: T0, to_s: T1}");
      }
    } else {
      ctx.CheckKeys(ref, {"from_s", "to_s"}, "cluster_reference");
      if (!ref["from_s"] || !ref["to_s"]) ctx.Fail(ref, "cluster_reference needs both from_s and to_s");
      map.reference_from_s = ctx.Number(ref["from_s"], "cluster_reference from_s");
      map.reference_to_s = ctx.Number(ref["to_s"], "cluster_reference to_s");
      if (!(*map.reference_to_s >= *map.reference_from_s)) ctx.Fail(ref, "cluster_reference: to_s must be >= from_s");
    }
  }
  const YAML::Node list = root["sensors"];
  if (!list || !list.IsSequence() || list.size() == 0) ctx.Fail(root, "sensor map: 'sensors' must be a non-empty list");
  std::map<std::string, int> lines;
  for (const auto& n : list) {
    SensorMapEntry e = ParseEntry(ctx, n);
    if (const auto it = lines.find(e.name); it != lines.end()) {
      ctx.Fail(n, fmt::format("sensor '{}' is defined twice (first at line {})", e.name, it->second));
    }
    lines.emplace(e.name, e.line);
    map.sensors.push_back(std::move(e));
  }
  return map;
}
}  // namespace

SensorMap ParseSensorMap(std::string_view text, const std::string& source) {
  return WithYamlErrors(source, [&] { return ParseMap(text, source); });
}

std::vector<std::string> BuiltinSensorMaps() {
  const std::string prefix = "sensor-maps/", suffix = ".yaml";
  std::vector<std::string> out;
  for (const std::string& key : BuiltinDataKeys()) {
    if (key.rfind(prefix, 0) == 0 && key.size() > prefix.size() + suffix.size() &&
        key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0) {
      out.push_back(key.substr(prefix.size(), key.size() - prefix.size() - suffix.size()));
    }
  }
  return out;
}

SensorMap LoadSensorMap(const std::string& path_or_builtin) {
  if (std::filesystem::is_regular_file(path_or_builtin)) {
    return ParseSensorMap(ReadFile(path_or_builtin, 64u << 20), path_or_builtin);
  }
  if (const char* text = FindBuiltinData("sensor-maps/" + path_or_builtin + ".yaml")) {
    return ParseSensorMap(text, "builtin:" + path_or_builtin);
  }
  const auto builtins = BuiltinSensorMaps();
  const auto close = CloseMatches(path_or_builtin, builtins);
  throw InputError("sensor map '" + path_or_builtin + "' is neither a file nor a built-in map; built-ins: " +
                   Join(builtins) + (close.empty() ? "" : " (did you mean " + Join(close, " or ") + "?)"));
}

// --- Applying a map ------------------------------------------------------------------

namespace {

// Per map entry, the data columns of its labels; empty for an optional entry left out.
std::vector<std::vector<int>> ResolveLabels(const SensorMap& map, const Measurements& data, const char* what,
                                            std::vector<std::string>* warnings) {
  std::map<std::string_view, int> index;
  std::set<std::string_view> repeated;
  for (std::size_t c = 0; c < data.num_sensors(); ++c) {
    if (!index.emplace(data.sensor_names[c], static_cast<int>(c)).second) repeated.insert(data.sensor_names[c]);
  }
  // Vicon prefixes labels with the subject's name ("P01:LASI"): a map label also matches
  // the part after the last ':' when exactly one data label ends that way.
  std::map<std::string_view, int> unprefixed;
  std::set<std::string_view> ambiguous;
  for (std::size_t c = 0; c < data.num_sensors(); ++c) {
    const std::string_view name = data.sensor_names[c];
    const auto colon = name.rfind(':');
    if (colon == std::string_view::npos || colon + 1 == name.size()) continue;
    if (!unprefixed.emplace(name.substr(colon + 1), static_cast<int>(c)).second) ambiguous.insert(name.substr(colon + 1));
  }
  auto find = [&](const std::string& label) {
    if (const auto it = index.find(label); it != index.end()) return it->second;
    if (const auto it = unprefixed.find(label); it != unprefixed.end() && !ambiguous.count(label)) return it->second;
    return -1;
  };
  std::vector<std::vector<int>> columns(map.sensors.size());
  std::vector<std::string> missing, problems;
  std::size_t wanted = 0;
  for (std::size_t i = 0; i < map.sensors.size(); ++i) {
    const SensorMapEntry& e = map.sensors[i];
    std::vector<int> cols;
    std::vector<std::string> absent;
    if (!e.optional) wanted += e.labels.size();
    for (const std::string& label : e.labels) {
      const int column = find(label);
      if (column < 0) {
        absent.push_back(label);
        continue;
      }
      const std::string& found = data.sensor_names[static_cast<std::size_t>(column)];
      if (repeated.count(found)) {
        problems.push_back(fmt::format("  {}: sensor '{}': label '{}' appears more than once in the {}", map.Where(e.line),
                                       e.name, found, what));
      }
      const SensorKind k = data.kinds[static_cast<std::size_t>(column)];
      const bool ok = e.source == MapSource::kImu         ? MeasuresOrientation(k)
                      : e.source == MapSource::kRigidBody ? k == SensorKind::kCombined
                                                          : MeasuresPosition(k);
      if (!ok) {
        problems.push_back(fmt::format("  {}: sensor '{}': label '{}' is a{} {} sensor in the {}, but {} needs {}",
                                       map.Where(e.line), e.name, label, k == SensorKind::kOrientation ? "n" : "",
                                       ToString(k), what, ToString(e.source),
                                       e.source == MapSource::kImu         ? "orientations"
                                       : e.source == MapSource::kRigidBody ? "a combined (6-DOF) sensor"
                                                                           : "positions"));
      }
      cols.push_back(column);
    }
    if (absent.empty()) {
      columns[i] = std::move(cols);
    } else if (e.optional) {
      if (warnings) {
        warnings->push_back(fmt::format("{}: optional sensor '{}' left out: {} not in the {}", map.Where(e.line), e.name,
                                        "'" + Join(absent, "', '") + "'", what));
      }
    } else {
      for (const std::string& label : absent) {
        const auto close = CloseMatches(label, data.sensor_names);
        missing.push_back(fmt::format("  {}: sensor '{}': label '{}' is not in the {}{}", map.Where(e.line), e.name, label,
                                      what, close.empty() ? "" : "; did you mean " + Join(close, " or ") + "?"));
      }
    }
  }
  if (!missing.empty()) {
    std::string msg = fmt::format("sensor map {}: {} of the labels it needs are not in the {}:\n{}", map.source,
                                  missing.size(), what, Join(missing, "\n"));
    if (missing.size() == wanted) {
      msg += fmt::format("\nnone of the map's labels is there: is it the right map? (the {} has {} labels, e.g. {})", what,
                         data.num_sensors(),
                         Join(std::vector<std::string>(data.sensor_names.begin(),
                                                       data.sensor_names.begin() +
                                                           static_cast<std::ptrdiff_t>(std::min<std::size_t>(5, data.num_sensors())))));
    } else {
      msg += "\nmark sensors that a trial may lack with 'optional: true'";
    }
    throw InputError(msg);
  }
  if (!problems.empty()) throw InputError("sensor map " + map.source + " does not fit the " + what + ":\n" + Join(problems, "\n"));
  return columns;
}

// A cluster's own frame from its markers alone, so that one cluster gives the same frame
// in every trial: origin at the centroid, 1-axis from the first marker to the second,
// 3-axis normal to the plane of those two and the marker farthest from their line.
std::optional<Pose> ClusterFrame(const std::vector<Vec3>& p) {
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& x : p) centroid += x;
  centroid /= static_cast<double>(p.size());
  const Vec3 x = p[1] - p[0];
  if (x.norm() < kClusterMinSpread_m) return std::nullopt;
  const Vec3 x_hat = x.normalized();
  Vec3 normal = Vec3::Zero();
  for (std::size_t k = 2; k < p.size(); ++k) {
    const Vec3 n = x_hat.cross(p[k] - p[0]);
    if (n.norm() > normal.norm()) normal = n;
  }
  if (normal.norm() < kClusterMinSpread_m) return std::nullopt;
  Pose X;
  X.R.col(0) = x_hat;
  X.R.col(2) = normal.normalized();
  X.R.col(1) = X.R.col(2).cross(x_hat);
  X.p = centroid;
  return X;
}

// The cluster's marker layout in its own frame, averaged over the reference frames.
std::vector<Vec3> ClusterLayout(const SensorMap& map, const SensorMapEntry& e, const std::vector<int>& cols,
                                const Measurements& data, const char* what) {
  const std::size_t n = cols.size();
  std::vector<Vec3> sum(n, Vec3::Zero()), p(n);
  int used = 0;
  bool collinear = false;
  for (std::size_t f = 0; f < data.num_frames(); ++f) {
    const double t = data.time_s[f];
    if (map.reference_from_s && (t < *map.reference_from_s - 1e-9 || t > *map.reference_to_s + 1e-9)) continue;
    bool all = true;
    for (std::size_t k = 0; k < n && all; ++k) {
      const Sample& s = data.at(f, static_cast<std::size_t>(cols[k]));
      all = s.valid();
      p[k] = s.p_world;
    }
    if (!all) continue;
    const auto X = ClusterFrame(p);
    if (!X) {
      collinear = true;
      continue;
    }
    const Pose Xi = X->Inverse();
    for (std::size_t k = 0; k < n; ++k) sum[k] += Xi * p[k];
    ++used;
    if (!map.reference_from_s) break;  // first complete frame only
  }
  if (used == 0) {
    const std::string when = map.reference_from_s
                                 ? fmt::format(" in the cluster_reference interval {}–{} s", *map.reference_from_s, *map.reference_to_s)
                                 : "";
    throw InputError(fmt::format("{}: cluster '{}': no frame{} of the {} has all of its markers ({}) present{}",
                                 map.Where(e.line), e.name, when, what, Join(e.labels),
                                 collinear ? " and off one line (they are within 5 mm of a line)" : ""));
  }
  for (Vec3& v : sum) v /= static_cast<double>(used);
  return sum;
}

}  // namespace

Measurements ApplySensorMap(const SensorMap& map, const Measurements& raw, const Measurements* reference_trial,
                            std::vector<std::string>* warnings) {
  const auto columns = ResolveLabels(map, raw, "data", warnings);
  std::vector<std::vector<int>> ref_columns;
  if (reference_trial) ref_columns = ResolveLabels(map, *reference_trial, "reference trial", nullptr);

  Measurements out;
  out.time_s = raw.time_s;
  out.events = raw.events;
  std::vector<std::size_t> entries;
  for (std::size_t i = 0; i < map.sensors.size(); ++i) {
    if (columns[i].empty()) continue;
    entries.push_back(i);
    out.sensor_names.push_back(map.sensors[i].name);
    out.kinds.push_back(map.sensors[i].kind());
  }
  const std::size_t nf = raw.num_frames(), ns = entries.size();
  out.samples.assign(nf * ns, Sample{0.0, Vec3::Zero(), Mat3::Identity()});
  const Mat3& R = map.R_world_data;
  std::vector<Vec3> world;
  std::vector<double> weights;
  for (std::size_t j = 0; j < ns; ++j) {
    const SensorMapEntry& e = map.sensors[entries[j]];
    const std::vector<int>& cols = columns[entries[j]];
    if (e.source != MapSource::kCluster) {
      const auto c = static_cast<std::size_t>(cols[0]);
      for (std::size_t f = 0; f < nf; ++f) {
        const Sample& s = raw.at(f, c);
        Sample& o = out.at(f, j);
        o.quality = s.quality;
        if (!s.valid()) continue;
        if (MeasuresPosition(e.kind())) o.p_world = R * s.p_world;
        if (MeasuresOrientation(e.kind())) o.R_world = R * s.R_world;
      }
      continue;
    }
    const bool from_reference = reference_trial && !ref_columns[entries[j]].empty();
    const std::vector<Vec3> layout =
        from_reference ? ClusterLayout(map, e, ref_columns[entries[j]], *reference_trial, "reference trial")
                       : ClusterLayout(map, e, cols, raw, "data");
    world.assign(cols.size(), Vec3::Zero());
    weights.assign(cols.size(), 0.0);
    int lost = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      double quality = 1.0;
      int valid = 0;
      for (std::size_t k = 0; k < cols.size(); ++k) {
        const Sample& s = raw.at(f, static_cast<std::size_t>(cols[k]));
        weights[k] = s.valid() ? s.quality : 0.0;
        world[k] = s.valid() ? s.p_world : Vec3::Zero();
        if (s.valid()) {
          ++valid;
          quality = std::min(quality, s.quality);
        }
      }
      Sample& o = out.at(f, j);
      if (valid < 3) {
        lost += valid > 0;
        continue;
      }
      try {
        const Pose X = FitRigid(layout, world, weights, kFitCollinear_m).X_world_local;
        o.quality = quality;
        o.p_world = R * X.p;
        o.R_world = R * X.R;
      } catch (const InputError&) {
        ++lost;  // the valid markers are on a line: no orientation this frame
      }
    }
    if (lost > 0 && warnings) {
      warnings->push_back(fmt::format("{}: cluster '{}' has quality 0 in {} frames where some of its markers were seen "
                                      "but fewer than 3 off one line",
                                      map.Where(e.line), e.name, lost));
    }
  }
  if (warnings) {
    std::set<int> used;
    for (std::size_t i : entries) used.insert(columns[i].begin(), columns[i].end());
    std::vector<std::string> dropped;
    for (std::size_t c = 0; c < raw.num_sensors(); ++c) {
      if (!used.count(static_cast<int>(c))) dropped.push_back(raw.sensor_names[c]);
    }
    if (!dropped.empty()) {
      const std::size_t shown = std::min<std::size_t>(dropped.size(), 6);
      warnings->push_back(fmt::format("sensor map {}: {} data labels are not in the map and were left out ({}{})",
                                      map.source, dropped.size(),
                                      Join(std::vector<std::string>(dropped.begin(), dropped.begin() + static_cast<std::ptrdiff_t>(shown))),
                                      dropped.size() > shown ? ", ..." : ""));
    }
  }
  return out;
}

std::vector<SensorSpec> SensorSpecsFromMap(const SensorMap& map, const Model& model, const Measurements* mapped) {
  std::vector<std::string> segments;
  for (const Segment& s : model.segments()) segments.push_back(s.name);
  std::vector<SensorSpec> out;
  for (const SensorMapEntry& e : map.sensors) {
    if (mapped && mapped->FindSensor(e.name) < 0) continue;
    if (model.FindSegment(e.segment) < 0) {
      const auto close = CloseMatches(e.segment, segments);
      throw InputError::AtLine(map.source, e.line,
                               fmt::format("sensor '{}': model '{}' has no segment '{}'; {}", e.name, model.name(), e.segment,
                                           close.empty() ? "its segments: " + Join(segments)
                                                         : "did you mean " + Join(close, " or ") + "?"));
    }
    SensorSpec s;
    s.name = e.name;
    s.kind = std::string(ToString(e.kind()));
    s.segment = e.segment;
    if (e.placement != Placement::kCalibrate) s.X_segment_sensor = e.X_segment_sensor;
    s.at = {map.source, e.line};
    out.push_back(std::move(s));
  }
  return out;
}

// --- First-approximation placement ------------------------------------------------------

FramePlacement PlaceSensorsFromFrame(const Model& model, const SensorMap& map, const Measurements& mapped,
                                     std::optional<std::size_t> frame) {
  if (mapped.num_frames() == 0) throw InputError("sensor placement: the measurements hold no frames");
  FramePlacement out;
  out.sensors = SensorSpecsFromMap(map, model, &mapped);
  const std::size_t ns = out.sensors.size(), nseg = model.segments().size();
  std::vector<const SensorMapEntry*> entry(ns);
  std::vector<std::size_t> column(ns);
  std::vector<int> segment(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    entry[i] = &map.sensors[static_cast<std::size_t>(map.Find(out.sensors[i].name))];
    column[i] = static_cast<std::size_t>(mapped.FindSensor(out.sensors[i].name));
    segment[i] = model.FindSegment(out.sensors[i].segment);
  }
  if (frame) {
    if (*frame >= mapped.num_frames()) {
      throw InputError(fmt::format("sensor placement: frame {} does not exist (the data have {})", *frame, mapped.num_frames()));
    }
    out.frame = *frame;
  } else {
    int best = -1;
    for (std::size_t f = 0; f < mapped.num_frames(); ++f) {
      int valid = 0;
      for (std::size_t i = 0; i < ns; ++i) valid += mapped.at(f, column[i]).valid();
      if (valid > best) {
        best = valid;
        out.frame = f;
      }
      if (valid == static_cast<int>(ns)) break;
    }
  }
  out.time_s = mapped.time_s[out.frame];
  auto sample = [&](std::size_t i) -> const Sample& { return mapped.at(out.frame, column[i]); };
  auto placed = [&](std::size_t i) { return entry[i]->placement != Placement::kCalibrate && sample(i).valid(); };

  // The posture: segments are stored parents first, so a parent is always fitted before
  // its children. A segment that cannot be fitted keeps its reference joint rotation.
  std::vector<Pose> X(nseg);
  std::vector<bool> fitted(nseg, false);
  out.segment_fit_rms_m.assign(nseg, -1.0);
  for (std::size_t seg = 0; seg < nseg; ++seg) {
    const int pj = model.segments()[seg].parent_joint;
    const bool anchored = pj >= 0 && fitted[static_cast<std::size_t>(model.joints()[static_cast<std::size_t>(pj)].parent)];
    Vec3 anchor_local = Vec3::Zero(), anchor_world = Vec3::Zero();
    if (pj >= 0) {
      const Joint& joint = model.joints()[static_cast<std::size_t>(pj)];
      const Pose X_world_jointP = X[static_cast<std::size_t>(joint.parent)] * joint.X_parent_jointP;
      X[seg] = X_world_jointP * joint.X_child_jointC.Inverse();
      anchor_local = joint.X_child_jointC.p;
      anchor_world = X_world_jointP.p;
    }
    std::vector<Vec3> local, world;
    std::optional<Mat3> R_from_sensor;
    std::optional<Pose> X_from_combined;
    for (std::size_t i = 0; i < ns; ++i) {
      if (segment[i] != static_cast<int>(seg) || !placed(i)) continue;
      const Pose& c = out.sensors[i].X_segment_sensor;
      const Sample& s = sample(i);
      const SensorKind kind = entry[i]->kind();
      if (kind == SensorKind::kCombined && !X_from_combined) {
        const Mat3 R = s.R_world * c.R.transpose();
        X_from_combined = Pose{R, s.p_world - R * c.p};
      } else if (kind == SensorKind::kOrientation && !R_from_sensor) {
        R_from_sensor = s.R_world * c.R.transpose();
      } else if (kind == SensorKind::kPosition) {
        local.push_back(c.p);
        world.push_back(s.p_world);
      }
    }
    // The rotation comes from the segment's own sensors; a child's position always from
    // its joint, so that the posture is one the model can take (joints closed) and the
    // frame placed from it fits exactly. Only the root is free.
    std::optional<Mat3> R;
    std::optional<Vec3> p_free;
    if (X_from_combined) {
      R = X_from_combined->R;
      p_free = X_from_combined->p;
    } else if (R_from_sensor) {
      R = R_from_sensor;
    } else if (local.size() >= 3) {
      try {
        const Pose Xf = FitRigid(local, world, {}, kFitCollinear_m).X_world_local;
        R = Xf.R;
        p_free = Xf.p;
      } catch (const InputError&) {
        // the markers are on a line: the joint centre may still make a triangle, below
      }
    }
    if (!R && anchored && local.size() >= 2) {
      std::vector<Vec3> l = local, w = world;
      l.insert(l.begin(), anchor_local);
      w.insert(w.begin(), anchor_world);
      try {
        R = FitRigid(l, w, {}, kFitCollinear_m).X_world_local.R;
      } catch (const InputError&) {
      }
    }
    if (!R && anchored && !local.empty()) {
      // The joint centre and one marker: turn the reference orientation the least that
      // points the joint→marker direction at the measured marker.
      const Vec3 a = (X[seg].R * (local[0] - anchor_local)).normalized(), b = (world[0] - anchor_world).normalized();
      const Vec3 axis = a.cross(b);
      const double angle = std::atan2(axis.norm(), a.dot(b));
      R = axis.norm() > 1e-12 ? Mat3(ExpSO3(axis.normalized() * angle) * X[seg].R) : X[seg].R;
    }
    if (R && (pj >= 0 || p_free || !local.empty())) {
      X[seg].R = *R;
      if (pj >= 0) {
        X[seg].p = anchor_world - X[seg].R * anchor_local;
      } else if (p_free) {
        X[seg].p = *p_free;
      } else {
        Vec3 p = Vec3::Zero();
        for (std::size_t k = 0; k < local.size(); ++k) p += world[k] - X[seg].R * local[k];
        X[seg].p = p / static_cast<double>(local.size());
      }
      fitted[seg] = true;
    }
    if (fitted[seg]) {
      double sq = 0.0;
      for (std::size_t k = 0; k < local.size(); ++k) sq += (X[seg] * local[k] - world[k]).squaredNorm();
      out.segment_fit_rms_m[seg] = local.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(local.size()));
    } else if (seg == static_cast<std::size_t>(model.root())) {
      throw InputError(fmt::format(
          "sensor map {}: cannot fit the root segment '{}' of model '{}' at frame {} (t = {} s): it needs 3 sensors with "
          "a position in the map (placement given or approximate) off one line, or one combined sensor with a pose "
          "(orientation sensors alone never fix a position, thesis 5.3); it has {} such positions valid there",
          map.source, model.segments()[seg].name, model.name(), out.frame, out.time_s, local.size()));
    }
  }

  out.X_world_segment = X;
  int moved = 0, kept = 0;
  std::vector<std::string> errors, unfitted;
  for (std::size_t i = 0; i < ns; ++i) {
    if (entry[i]->placement == Placement::kGiven) continue;
    const auto seg = static_cast<std::size_t>(segment[i]);
    const Sample& s = sample(i);
    if (!fitted[seg] || !s.valid()) {
      const std::string why = !fitted[seg] ? "its segment '" + model.segments()[seg].name + "' could not be fitted"
                                           : fmt::format("it has no valid sample at frame {}", out.frame);
      if (entry[i]->placement == Placement::kApproximate) {
        ++kept;
        unfitted.push_back(out.sensors[i].name);
      } else {
        errors.push_back(fmt::format("  {}: sensor '{}' (placement calibrate): {}", map.Where(entry[i]->line),
                                     out.sensors[i].name, why));
      }
      continue;
    }
    Pose& c = out.sensors[i].X_segment_sensor;
    const SensorKind kind = entry[i]->kind();
    if (MeasuresPosition(kind)) c.p = X[seg].Inverse() * s.p_world;
    if (MeasuresOrientation(kind)) c.R = Orthonormalize(X[seg].R.transpose() * s.R_world);
    ++moved;
  }
  if (!errors.empty()) {
    throw InputError(fmt::format("sensor map {}: {} sensors have no placement and cannot be placed from the data (that "
                                 "needs calibration, or positions in the map):\n{}",
                                 map.source, errors.size(), Join(errors, "\n")));
  }
  std::vector<std::string> rms;
  for (std::size_t seg = 0; seg < nseg; ++seg) {
    if (out.segment_fit_rms_m[seg] >= 0.0) rms.push_back(fmt::format("{} {:.1f}", model.segments()[seg].name, out.segment_fit_rms_m[seg] * 1e3));
  }
  out.notes.push_back(fmt::format(
      "placed {} sensors of map {} from frame {} (t = {} s): model '{}' in the posture fitted there to the map's "
      "approximate positions, which lie that far from the data (RMS mm: {}; mostly the model's segment lengths "
      "against the subject's). A first approximation, not calibration: segment lengths and joint centres stay the "
      "model's",
      moved, map.source, out.frame, out.time_s, model.name(), Join(rms)));
  if (kept > 0) {
    out.notes.push_back(fmt::format("kept the map's approximate positions of {} sensors that could not be placed from "
                                    "that frame: {}",
                                    kept, Join(unfitted)));
  }
  return out;
}

Model ModelWithMapSensors(const Model& model, const SensorMap& map, const Measurements& mapped,
                          std::vector<std::string>* notes) {
  bool all_given = true;
  for (const SensorMapEntry& e : map.sensors) {
    if (mapped.FindSensor(e.name) >= 0 && e.placement != Placement::kGiven) all_given = false;
  }
  if (all_given) return WithSensors(model, SensorSpecsFromMap(map, model, &mapped));
  FramePlacement p = PlaceSensorsFromFrame(model, map, mapped);
  if (notes) notes->insert(notes->end(), p.notes.begin(), p.notes.end());
  return WithSensors(model, p.sensors);
}

}  // namespace kinefit
