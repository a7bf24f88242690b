#include "kinefit/model/model_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <map>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/common/yaml_errors.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/builtin_data.h"

namespace kinefit {

namespace {

struct Ctx {
  std::string file;
  SourceRef At(const YAML::Node& n) const { return {file, n.Mark().line >= 0 ? n.Mark().line + 1 : 0}; }
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& msg) const { throw InputError(At(n).Prefix() + msg); }
};

void CheckKeys(const Ctx& ctx, const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& what) {
  if (!map.IsMap()) ctx.Fail(map, what + " must be a mapping (key: value)");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string msg = what + ": unknown key '" + key + "'";
      const auto close = CloseMatches(key, allowed);
      msg += close.empty() ? "; allowed: " + Join(allowed) : "; did you mean " + Join(close, " or ") + "?";
      ctx.Fail(kv.first, msg);
    }
  }
}

std::string GetString(const Ctx& ctx, const YAML::Node& map, const std::string& key, const std::string& what,
                      const std::string* fallback = nullptr) {
  const YAML::Node n = map[key];
  if (!n) {
    if (fallback) return *fallback;
    ctx.Fail(map, what + ": missing '" + key + "'");
  }
  if (!n.IsScalar()) ctx.Fail(n, what + ": '" + key + "' must be a single value");
  return n.as<std::string>();
}

double GetNumber(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) ctx.Fail(n, what + " must be a number");
  const auto v = ParseDouble(n.as<std::string>());
  if (!v || !std::isfinite(*v)) ctx.Fail(n, what + " must be a finite number, got '" + n.as<std::string>() + "'");
  return *v;
}

Vec3 GetVec3(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  if (!n.IsSequence() || n.size() != 3) ctx.Fail(n, what + " must be a list of 3 numbers, e.g. [0, 0, -0.4]");
  return {GetNumber(ctx, n[0], what), GetNumber(ctx, n[1], what), GetNumber(ctx, n[2], what)};
}

// A pose: position (m) plus either rotation (3 rows of a matrix) or bryant_deg (1-2-3).
// Non-orthonormal rotations are rejected by BuildModel, which knows the entry's line.
Pose GetPose(const Ctx& ctx, const YAML::Node& map, const std::string& what) {
  Pose X;
  if (map["position"]) X.p = GetVec3(ctx, map["position"], what + " position");
  if (map["rotation"] && map["bryant_deg"]) ctx.Fail(map, what + ": give either rotation or bryant_deg, not both");
  if (const YAML::Node r = map["rotation"]) {
    if (!r.IsSequence() || r.size() != 3) ctx.Fail(r, what + " rotation must be 3 rows of 3 numbers");
    for (int i = 0; i < 3; ++i) X.R.row(i) = GetVec3(ctx, r[i], what + " rotation row").transpose();
  }
  if (const YAML::Node b = map["bryant_deg"]) X.R = MatrixFromBryant123(GetVec3(ctx, b, what + " bryant_deg") * kRadPerDeg);
  return X;
}

SensorSpec ParseSensor(const Ctx& ctx, const YAML::Node& n) {
  CheckKeys(ctx, n, {"name", "type", "segment", "position", "rotation", "bryant_deg"}, "sensor");
  SensorSpec s;
  s.name = GetString(ctx, n, "name", "sensor");
  s.kind = GetString(ctx, n, "type", "sensor '" + s.name + "'");
  s.segment = GetString(ctx, n, "segment", "sensor '" + s.name + "'");
  s.X_segment_sensor = GetPose(ctx, n, "sensor '" + s.name + "'");
  s.at = ctx.At(n);
  return s;
}

std::vector<SensorSpec> ParseSensorList(const Ctx& ctx, const YAML::Node& list) {
  if (!list.IsSequence()) ctx.Fail(list, "'sensors' must be a list");
  std::vector<SensorSpec> out;
  for (const auto& n : list) out.push_back(ParseSensor(ctx, n));
  return out;
}

YAML::Node LoadYaml(std::string_view text, const std::string& file) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    throw InputError::AtLine(file, e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
}

const std::string kSoft = "soft";
const std::string kBall = "ball";

std::vector<double> GetNumbers(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  if (!n.IsSequence()) ctx.Fail(n, what + " must be a list of numbers");
  std::vector<double> out;
  for (const auto& x : n) out.push_back(GetNumber(ctx, x, what));
  return out;
}

// A function in SI units (arguments and values in rad or m): {type: constant, value: v},
// {type: linear, coefficients: [slope…, intercept]}, {type: polynomial, coefficients: [high…low]},
// {type: natural_cubic_spline | piecewise_linear, x: […], y: […]},
// {type: multiplier, scale: s, function: {…}}.
Function ParseFunction(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  CheckKeys(ctx, n, {"type", "value", "coefficients", "x", "y", "scale", "function"}, what);
  const std::string type = GetString(ctx, n, "type", what);
  try {
    if (type == "constant") {
      if (!n["value"]) ctx.Fail(n, what + ": a constant needs 'value'");
      return Function::Constant(GetNumber(ctx, n["value"], what + " value"));
    }
    if (type == "linear" || type == "polynomial") {
      if (!n["coefficients"]) ctx.Fail(n, what + ": needs 'coefficients'");
      std::vector<double> c = GetNumbers(ctx, n["coefficients"], what + " coefficients");
      if (type == "polynomial") return Function::Polynomial(c);
      if (c.size() < 2) ctx.Fail(n, what + ": a linear function needs [slope…, intercept]");
      const double b = c.back();
      c.pop_back();
      return Function::Linear(c, b);
    }
    if (type == "natural_cubic_spline" || type == "piecewise_linear") {
      if (!n["x"] || !n["y"]) ctx.Fail(n, what + ": needs 'x' and 'y' knot lists");
      auto x = GetNumbers(ctx, n["x"], what + " x"), y = GetNumbers(ctx, n["y"], what + " y");
      return type == "piecewise_linear" ? Function::PiecewiseLinear(x, y) : Function::NaturalCubicSpline(x, y);
    }
    if (type == "multiplier") {
      if (!n["scale"] || !n["function"]) ctx.Fail(n, what + ": a multiplier needs 'scale' and 'function'");
      return Function::Multiplier(GetNumber(ctx, n["scale"], what + " scale"), ParseFunction(ctx, n["function"], what));
    }
  } catch (const InputError& e) {
    if (std::string(e.what()).find(ctx.file) != std::string::npos) throw;
    ctx.Fail(n, what + ": " + e.what());
  }
  ctx.Fail(n, what + ": unknown function type '" + type +
                  "' (constant, linear, polynomial, natural_cubic_spline, piecewise_linear, multiplier)");
}

// Angles in degrees (`_deg` keys), translations in metres (`_m` keys), as elsewhere in files.
CoordinateSpec ParseCoordinate(const Ctx& ctx, const YAML::Node& n, const std::string& joint) {
  CheckKeys(ctx, n, {"name", "unit", "default_deg", "default_m", "range_deg", "range_m", "clamped", "locked"},
            "coordinate of joint '" + joint + "'");
  CoordinateSpec c;
  c.name = GetString(ctx, n, "name", "coordinate of joint '" + joint + "'");
  const std::string what = "coordinate '" + c.name + "'";
  const std::string empty;
  c.unit = GetString(ctx, n, "unit", what, &empty);
  const bool deg = n["default_deg"] || n["range_deg"];
  if (deg && (n["default_m"] || n["range_m"])) ctx.Fail(n, what + ": give _deg keys for an angle or _m keys for a translation, not both");
  if (deg && c.unit.empty()) c.unit = "rad";
  if ((n["default_m"] || n["range_m"]) && c.unit.empty()) c.unit = "m";
  const double scale = deg ? kRadPerDeg : 1.0;
  for (const char* key : {"default_deg", "default_m"}) {
    if (n[key]) c.default_value = GetNumber(ctx, n[key], what + " " + key) * scale;
  }
  for (const char* key : {"range_deg", "range_m"}) {
    if (!n[key]) continue;
    const auto r = GetNumbers(ctx, n[key], what + " " + key);
    if (r.size() != 2) ctx.Fail(n[key], what + ": " + key + " must be [lower, upper]");
    c.range_min = r[0] * scale;
    c.range_max = r[1] * scale;
  }
  for (const char* key : {"clamped", "locked"}) {
    if (!n[key]) continue;
    const std::string v = n[key].as<std::string>();
    if (v != "true" && v != "false") ctx.Fail(n[key], what + ": " + key + " must be true or false");
    (std::string(key) == "clamped" ? c.clamped : c.locked) = v == "true";
  }
  c.at = ctx.At(n);
  return c;
}

TransformAxisSpec ParseTransformAxis(const Ctx& ctx, const YAML::Node& n, const std::string& what) {
  CheckKeys(ctx, n, {"axis", "coordinates", "function"}, what);
  TransformAxisSpec t;
  if (!n["axis"]) ctx.Fail(n, what + ": missing 'axis'");
  t.axis = GetVec3(ctx, n["axis"], what + " axis");
  if (const YAML::Node c = n["coordinates"]) {
    if (!c.IsSequence()) ctx.Fail(c, what + ": 'coordinates' must be a list of names");
    for (const auto& x : c) t.coordinates.push_back(x.as<std::string>());
  }
  if (n["function"]) t.function = ParseFunction(ctx, n["function"], what + " function");
  return t;
}

JointSpec ParseJoint(const Ctx& ctx, const YAML::Node& n) {
  CheckKeys(ctx, n, {"name", "type", "parent", "child", "parent_frame", "child_frame", "coordinates", "axes", "transform"},
            "joint");
  JointSpec j;
  j.name = GetString(ctx, n, "name", "joint");
  j.type = GetString(ctx, n, "type", "joint '" + j.name + "'", &kBall);
  j.parent = GetString(ctx, n, "parent", "joint '" + j.name + "'");
  j.child = GetString(ctx, n, "child", "joint '" + j.name + "'");
  for (const char* key : {"parent_frame", "child_frame"}) {
    if (const YAML::Node f = n[key]) {
      CheckKeys(ctx, f, {"position", "rotation", "bryant_deg"}, std::string("joint '") + j.name + "' " + key);
      (std::string(key) == "parent_frame" ? j.X_parent_jointP : j.X_child_jointC) = GetPose(ctx, f, "joint '" + j.name + "' " + key);
    }
  }
  if (const YAML::Node c = n["coordinates"]) {
    if (!c.IsSequence()) ctx.Fail(c, "joint '" + j.name + "': 'coordinates' must be a list");
    for (const auto& x : c) j.coordinates.push_back(ParseCoordinate(ctx, x, j.name));
  }
  if (const YAML::Node a = n["axes"]) {
    if (!a.IsSequence()) ctx.Fail(a, "joint '" + j.name + "': 'axes' must be a list of [x, y, z]");
    for (const auto& x : a) j.axes.push_back(GetVec3(ctx, x, "joint '" + j.name + "' axis"));
  }
  if (const YAML::Node t = n["transform"]) {
    if (!t.IsSequence() || t.size() != 6) {
      ctx.Fail(t, "joint '" + j.name + "': 'transform' must list 6 axes (rotation1..3, translation1..3)");
    }
    for (std::size_t i = 0; i < 6; ++i) {
      j.transform.push_back(ParseTransformAxis(ctx, t[i], "joint '" + j.name + "' " + (i < 3 ? "rotation" : "translation") +
                                                              std::to_string(i % 3 + 1)));
    }
  }
  j.at = ctx.At(n);
  return j;
}

CouplerSpec ParseCoupler(const Ctx& ctx, const YAML::Node& n) {
  CheckKeys(ctx, n, {"name", "dependent", "independent", "function"}, "coupler");
  CouplerSpec c;
  c.name = GetString(ctx, n, "name", "coupler");
  const std::string what = "coupler '" + c.name + "'";
  c.dependent = GetString(ctx, n, "dependent", what);
  const YAML::Node ind = n["independent"];
  if (!ind) ctx.Fail(n, what + ": missing 'independent' (a list of coordinate names)");
  if (ind.IsScalar()) c.independent.push_back(ind.as<std::string>());
  else for (const auto& x : ind) c.independent.push_back(x.as<std::string>());
  if (n["function"]) c.function = ParseFunction(ctx, n["function"], what + " function");
  c.at = ctx.At(n);
  return c;
}

std::string ResolveText(const std::string& name_or_path, const std::string& kind,
                        const std::vector<std::string>& builtins, std::string* display_name) {
  if (std::filesystem::is_regular_file(name_or_path)) {
    *display_name = name_or_path;
    return ReadFile(name_or_path, 64u << 20);
  }
  if (const char* text = FindBuiltinData(kind + "/" + name_or_path + ".yaml")) {
    *display_name = "builtin:" + name_or_path;
    return text;
  }
  std::string msg = "'" + name_or_path + "' is neither a file nor a built-in " + (kind == "models" ? "model" : "sensor set");
  msg += "; built-ins: " + Join(builtins);
  const auto close = CloseMatches(name_or_path, builtins);
  if (!close.empty()) msg += " (did you mean " + Join(close, " or ") + "?)";
  throw InputError(msg);
}

std::vector<std::string> BuiltinNames(const std::string& kind) {
  std::vector<std::string> out;
  for (const std::string& key : BuiltinDataKeys()) {
    if (key.rfind(kind + "/", 0) == 0 && key.size() > kind.size() + 6) {
      out.push_back(key.substr(kind.size() + 1, key.size() - kind.size() - 6));
    }
  }
  return out;
}

std::string Num(double v) { return fmt::format("{}", v); }
std::string Vec(const Vec3& v) { return "[" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + "]"; }

std::string PoseYaml(const Pose& X) {
  std::string s = "position: " + Vec(X.p);
  if (!X.R.isIdentity(0.0)) {
    s += ", rotation: [" + Vec(X.R.row(0)) + ", " + Vec(X.R.row(1)) + ", " + Vec(X.R.row(2)) + "]";
  }
  return s;
}


std::string Nums(const std::vector<double>& v) {
  std::vector<std::string> parts;
  for (double x : v) parts.push_back(Num(x));
  return "[" + Join(parts) + "]";
}

std::string FunctionYaml(const Function& f) {
  switch (f.kind()) {
    case FunctionKind::kConstant: return "{type: constant, value: " + Num(f.coefficients()[0]) + "}";
    case FunctionKind::kLinear:
    case FunctionKind::kPolynomial:
      return "{type: " + std::string(ToString(f.kind())) + ", coefficients: " + Nums(f.coefficients()) + "}";
    case FunctionKind::kNaturalCubicSpline:
    case FunctionKind::kPiecewiseLinear:
      return "{type: " + std::string(ToString(f.kind())) + ", x: " + Nums(f.x()) + ", y: " + Nums(f.y()) + "}";
    case FunctionKind::kMultiplier:
      return "{type: multiplier, scale: " + Num(f.scale()) + ", function: " + FunctionYaml(*f.inner()) + "}";
  }
  return "{}";
}

std::string CoordinateYaml(const CoordinateSpec& c, bool angle) {
  std::string s = "{name: " + c.name;
  if (!c.unit.empty()) s += ", unit: " + c.unit;
  const double k = angle ? kDegPerRad : 1.0;
  const std::string suffix = angle ? "_deg" : "_m";
  if (c.default_value != 0.0) s += ", default" + suffix + ": " + Num(c.default_value * k);
  if (c.range_min || c.range_max) {
    const double lo = c.range_min.value_or(-std::numeric_limits<double>::infinity());
    const double hi = c.range_max.value_or(std::numeric_limits<double>::infinity());
    s += ", range" + suffix + ": [" + Num(lo * k) + ", " + Num(hi * k) + "]";
  }
  if (c.clamped) s += ", clamped: true";
  if (c.locked) s += ", locked: true";
  return s + "}";
}

// A joint as written in files; ball joints with default coordinates stay one line of keys.
std::string JointYaml(const JointSpec& j) {
  std::string out = "  - name: " + j.name + "\n    type: " + j.type + "\n    parent: " + j.parent + "\n    child: " + j.child + "\n";
  out += "    parent_frame: {" + PoseYaml(j.X_parent_jointP) + "}\n";
  out += "    child_frame: {" + PoseYaml(j.X_child_jointC) + "}\n";
  bool defaults = true;
  for (std::size_t k = 0; k < j.coordinates.size(); ++k) {
    const CoordinateSpec& c = j.coordinates[k];
    defaults = defaults && c.name == j.name + "_" + std::to_string(k + 1) && c.default_value == 0.0 && !c.range_min &&
               !c.range_max && !c.clamped && !c.locked;
  }
  if (!defaults) {
    out += "    coordinates:\n";
    const auto type = ParseJointType(j.type);
    for (std::size_t k = 0; k < j.coordinates.size(); ++k) {
      bool angle = j.coordinates[k].unit != "m";
      if (type == JointType::kPrismatic) angle = false;
      if (type == JointType::kPlanar) angle = k == 0;
      if (type == JointType::kFree) angle = k >= 3;
      out += "      - " + CoordinateYaml(j.coordinates[k], angle) + "\n";
    }
  }
  if (!j.axes.empty()) {
    out += "    axes: [";
    for (std::size_t k = 0; k < j.axes.size(); ++k) out += (k ? ", " : "") + Vec(j.axes[k]);
    out += "]\n";
  }
  if (!j.transform.empty()) {
    out += "    transform:\n";
    for (const TransformAxisSpec& t : j.transform) {
      out += "      - {axis: " + Vec(t.axis) + ", coordinates: [" + Join(t.coordinates) + "]";
      if (t.function) out += ", function: " + FunctionYaml(*t.function);
      out += "}\n";
    }
  }
  return out;
}
}  // namespace

namespace {
ModelSpec ParseModel(std::string_view text, const std::string& file) {
  const Ctx ctx{file};
  const YAML::Node root = LoadYaml(text, file);
  if (!root || root.IsNull()) throw InputError::InFile(file, "the model file is empty");
  CheckKeys(ctx, root, {"kinefit_model", "name", "segments", "joints", "couplers", "sensors", "locks"}, "model file");
  if (!root["kinefit_model"]) ctx.Fail(root, "not a kinefit model file: the first key must be 'kinefit_model: 1'");
  if (GetString(ctx, root, "kinefit_model", "model file") != "1") {
    ctx.Fail(root["kinefit_model"], "unsupported model file version '" + root["kinefit_model"].as<std::string>() + "' (expected 1)");
  }
  ModelSpec spec;
  spec.at = {file, 0};
  spec.name = root["name"] ? root["name"].as<std::string>() : std::filesystem::path(file).stem().string();
  const YAML::Node segs = root["segments"];
  if (!segs || !segs.IsSequence() || segs.size() == 0) ctx.Fail(root, "model file: 'segments' must be a non-empty list");
  for (const auto& n : segs) {
    CheckKeys(ctx, n, {"name", "length", "anatomical_rotation"}, "segment");
    SegmentSpec s;
    s.name = GetString(ctx, n, "name", "segment");
    if (n["length"]) {
      if (!n["length"].IsScalar()) ctx.Fail(n["length"], "segment '" + s.name + "': length must be a number");
      const auto v = ParseDouble(n["length"].as<std::string>());
      if (!v) ctx.Fail(n["length"], "segment '" + s.name + "': length must be a number of metres");
      s.length_m = *v;
    }
    if (const YAML::Node r = n["anatomical_rotation"]) {  // rows, as every rotation in the file
      if (!r.IsSequence() || r.size() != 3) ctx.Fail(r, "segment '" + s.name + "': anatomical_rotation must be 3 rows of 3 numbers");
      Mat3 R;
      for (int i = 0; i < 3; ++i) R.row(i) = GetVec3(ctx, r[i], "segment '" + s.name + "' anatomical_rotation row").transpose();
      s.R_segment_anatomical = R;
    }
    s.at = ctx.At(n);
    spec.segments.push_back(s);
  }
  if (const YAML::Node joints = root["joints"]) {
    if (!joints.IsSequence()) ctx.Fail(joints, "'joints' must be a list");
    for (const auto& n : joints) spec.joints.push_back(ParseJoint(ctx, n));
  }
  if (const YAML::Node couplers = root["couplers"]) {
    if (!couplers.IsSequence()) ctx.Fail(couplers, "'couplers' must be a list");
    for (const auto& n : couplers) spec.couplers.push_back(ParseCoupler(ctx, n));
  }
  if (const YAML::Node sensors = root["sensors"]) spec.sensors = ParseSensorList(ctx, sensors);
  if (const YAML::Node locks = root["locks"]) {
    if (!locks.IsSequence()) ctx.Fail(locks, "'locks' must be a list");
    for (const auto& n : locks) {
      CheckKeys(ctx, n, {"joint", "axis", "coordinate", "stiffness", "mode", "from_s", "to_s", "angle_deg", "value_m"}, "lock");
      LockSpec l;
      const std::string empty;
      l.coordinate = GetString(ctx, n, "coordinate", "lock", &empty);
      if (l.coordinate.empty()) {
        l.joint = GetString(ctx, n, "joint", "lock (give 'coordinate', or 'joint' and 'axis')");
        if (!n["axis"]) ctx.Fail(n, "lock on joint '" + l.joint + "': missing 'axis' (1, 2 or 3)");
        l.axis = static_cast<int>(GetNumber(ctx, n["axis"], "lock axis"));
        if (l.axis != GetNumber(ctx, n["axis"], "lock axis")) ctx.Fail(n["axis"], "lock axis must be 1, 2 or 3");
      } else if (n["joint"] || n["axis"]) {
        ctx.Fail(n, "lock on coordinate '" + l.coordinate + "': give 'coordinate' or 'joint' and 'axis', not both");
      }
      if (n["value_m"]) l.angle_rad = GetNumber(ctx, n["value_m"], "lock value_m");
      if (n["stiffness"]) l.stiffness = GetNumber(ctx, n["stiffness"], "lock stiffness");
      l.mode = GetString(ctx, n, "mode", "lock", &kSoft);
      if (n["from_s"]) l.t_begin_s = GetNumber(ctx, n["from_s"], "lock from_s");
      if (n["to_s"]) l.t_end_s = GetNumber(ctx, n["to_s"], "lock to_s");
      if (n["angle_deg"]) l.angle_rad = GetNumber(ctx, n["angle_deg"], "lock angle_deg") * kRadPerDeg;
      l.at = ctx.At(n);
      spec.locks.push_back(l);
    }
  }
  return spec;
}

std::vector<SensorSpec> ParseSensorSet(std::string_view text, const std::string& file) {
  const Ctx ctx{file};
  const YAML::Node root = LoadYaml(text, file);
  if (!root || root.IsNull()) throw InputError::InFile(file, "the sensor-set file is empty");
  CheckKeys(ctx, root, {"kinefit_sensors", "name", "sensors"}, "sensor-set file");
  if (!root["kinefit_sensors"]) ctx.Fail(root, "not a kinefit sensor-set file: the first key must be 'kinefit_sensors: 1'");
  if (GetString(ctx, root, "kinefit_sensors", "sensor-set file") != "1") {
    ctx.Fail(root["kinefit_sensors"],
             "unsupported sensor-set file version '" + root["kinefit_sensors"].as<std::string>() + "' (expected 1)");
  }
  if (!root["sensors"]) ctx.Fail(root, "sensor-set file: missing 'sensors'");
  return ParseSensorList(ctx, root["sensors"]);
}
}  // namespace

ModelSpec ParseModelYaml(std::string_view text, const std::string& file) {
  return WithYamlErrors(file, [&] { return ParseModel(text, file); });
}

std::vector<SensorSpec> ParseSensorSetYaml(std::string_view text, const std::string& file) {
  return WithYamlErrors(file, [&] { return ParseSensorSet(text, file); });
}

std::vector<std::string> BuiltinModels() { return BuiltinNames("models"); }
std::vector<std::string> BuiltinSensorSets() { return BuiltinNames("sensors"); }

std::vector<SensorSpec> LoadSensorSet(const std::string& sensors) {
  std::string display;
  const std::string text = ResolveText(sensors, "sensors", BuiltinSensorSets(), &display);
  return ParseSensorSetYaml(text, display);
}

Model LoadModel(const std::string& model, const std::string& sensors) {
  std::string display;
  const std::string text = ResolveText(model, "models", BuiltinModels(), &display);
  ModelSpec spec = ParseModelYaml(text, display);
  if (!sensors.empty()) spec.sensors = LoadSensorSet(sensors);
  return BuildModel(spec);
}

std::string ModelToYaml(const Model& model, std::string_view header_comment) {
  std::string out;
  if (!header_comment.empty()) {
    for (const auto line : SplitEach(header_comment, '\n')) out += "# " + std::string(line) + "\n";
  }
  out += "kinefit_model: 1\nname: " + model.name() + "\nsegments:\n";
  for (const Segment& s : model.segments()) {
    out += "  - {name: " + s.name + (s.length_m > 0.0 ? ", length: " + Num(s.length_m) : "");
    if (const auto& R = s.R_segment_anatomical) out += ", anatomical_rotation: [" + Vec(R->row(0)) + ", " + Vec(R->row(1)) + ", " + Vec(R->row(2)) + "]";
    out += "}\n";
  }
  out += "joints:\n";
  const ModelSpec spec = ToSpec(model);
  for (const JointSpec& j : spec.joints) out += JointYaml(j);
  if (!spec.couplers.empty()) {
    out += "couplers:\n";
    for (const CouplerSpec& c : spec.couplers) {
      std::vector<std::string> ind = c.independent;
      out += "  - {name: " + c.name + ", dependent: " + c.dependent + ", independent: [" + Join(ind) +
             "], function: " + FunctionYaml(c.function) + "}\n";
    }
  }
  if (!model.sensors().empty()) {
    out += "sensors:\n";
    for (const Sensor& s : model.sensors()) {
      out += "  - {name: " + s.name + ", type: " + std::string(ToString(s.kind)) + ", segment: " +
             model.segments()[s.segment].name + ", " + PoseYaml(s.X_segment_sensor) + "}\n";
    }
  }
  if (!model.locks().empty()) {
    out += "locks:\n";
    for (const JointLock& l : model.locks()) {
      const bool ball_axis = l.joint >= 0 && model.joints()[static_cast<std::size_t>(l.joint)].type == JointType::kBall;
      out += ball_axis ? "  - {joint: " + model.joints()[static_cast<std::size_t>(l.joint)].name + ", axis: " + std::to_string(l.axis + 1)
                       : "  - {coordinate: " + model.coordinates()[static_cast<std::size_t>(l.coordinate)].name;
      out += ", stiffness: " + Num(l.stiffness) + ", mode: " + (l.mode == LockMode::kHard ? "hard" : "soft");
      if (std::isfinite(l.t_begin_s)) out += ", from_s: " + Num(l.t_begin_s);
      if (std::isfinite(l.t_end_s)) out += ", to_s: " + Num(l.t_end_s);
      if (l.angle_rad != 0.0) out += ", angle_deg: " + Num(l.angle_rad * kDegPerRad);
      out += "}\n";
    }
  }
  return out;
}

}  // namespace kinefit
