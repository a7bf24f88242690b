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
  if (const YAML::Node b = map["bryant_deg"]) X.R = MatrixFromBryant123(GetVec3(ctx, b, what + " bryant_deg") * M_PI / 180.0);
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

}  // namespace

namespace {
ModelSpec ParseModel(std::string_view text, const std::string& file) {
  const Ctx ctx{file};
  const YAML::Node root = LoadYaml(text, file);
  if (!root || root.IsNull()) throw InputError::InFile(file, "the model file is empty");
  CheckKeys(ctx, root, {"kinefit_model", "name", "segments", "joints", "sensors", "locks"}, "model file");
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
    CheckKeys(ctx, n, {"name", "length"}, "segment");
    SegmentSpec s;
    s.name = GetString(ctx, n, "name", "segment");
    if (n["length"]) {
      if (!n["length"].IsScalar()) ctx.Fail(n["length"], "segment '" + s.name + "': length must be a number");
      const auto v = ParseDouble(n["length"].as<std::string>());
      if (!v) ctx.Fail(n["length"], "segment '" + s.name + "': length must be a number of metres");
      s.length_m = *v;
    }
    s.at = ctx.At(n);
    spec.segments.push_back(s);
  }
  if (const YAML::Node joints = root["joints"]) {
    if (!joints.IsSequence()) ctx.Fail(joints, "'joints' must be a list");
    for (const auto& n : joints) {
      CheckKeys(ctx, n, {"name", "type", "parent", "child", "parent_frame", "child_frame"}, "joint");
      JointSpec j;
      j.name = GetString(ctx, n, "name", "joint");
      j.type = GetString(ctx, n, "type", "joint '" + j.name + "'", &kBall);
      j.parent = GetString(ctx, n, "parent", "joint '" + j.name + "'");
      j.child = GetString(ctx, n, "child", "joint '" + j.name + "'");
      for (const char* key : {"parent_frame", "child_frame"}) {
        if (const YAML::Node f = n[key]) {
          CheckKeys(ctx, f, {"position", "rotation", "bryant_deg"}, std::string("joint '") + j.name + "' " + key);
          (std::string(key) == "parent_frame" ? j.X_parent_jointP : j.X_child_jointC) =
              GetPose(ctx, f, "joint '" + j.name + "' " + key);
        }
      }
      j.at = ctx.At(n);
      spec.joints.push_back(j);
    }
  }
  if (const YAML::Node sensors = root["sensors"]) spec.sensors = ParseSensorList(ctx, sensors);
  if (const YAML::Node locks = root["locks"]) {
    if (!locks.IsSequence()) ctx.Fail(locks, "'locks' must be a list");
    for (const auto& n : locks) {
      CheckKeys(ctx, n, {"joint", "axis", "stiffness", "mode", "from_s", "to_s", "angle_deg"}, "lock");
      LockSpec l;
      l.joint = GetString(ctx, n, "joint", "lock");
      if (!n["axis"]) ctx.Fail(n, "lock on joint '" + l.joint + "': missing 'axis' (1, 2 or 3)");
      l.axis = static_cast<int>(GetNumber(ctx, n["axis"], "lock axis"));
      if (l.axis != GetNumber(ctx, n["axis"], "lock axis")) ctx.Fail(n["axis"], "lock axis must be 1, 2 or 3");
      if (n["stiffness"]) l.stiffness = GetNumber(ctx, n["stiffness"], "lock stiffness");
      l.mode = GetString(ctx, n, "mode", "lock", &kSoft);
      if (n["from_s"]) l.t_begin_s = GetNumber(ctx, n["from_s"], "lock from_s");
      if (n["to_s"]) l.t_end_s = GetNumber(ctx, n["to_s"], "lock to_s");
      if (n["angle_deg"]) l.angle_rad = GetNumber(ctx, n["angle_deg"], "lock angle_deg") * M_PI / 180.0;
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
    out += "  - {name: " + s.name + (s.length_m > 0.0 ? ", length: " + Num(s.length_m) : "") + "}\n";
  }
  out += "joints:\n";
  for (const Joint& j : model.joints()) {
    out += "  - name: " + j.name + "\n    type: " + std::string(ToString(j.type)) + "\n    parent: " +
           model.segments()[j.parent].name + "\n    child: " + model.segments()[j.child].name + "\n";
    out += "    parent_frame: {" + PoseYaml(j.X_parent_jointP) + "}\n";
    out += "    child_frame: {" + PoseYaml(j.X_child_jointC) + "}\n";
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
      out += "  - {joint: " + model.joints()[l.joint].name + ", axis: " + std::to_string(l.axis + 1) +
             ", stiffness: " + Num(l.stiffness) + ", mode: " + (l.mode == LockMode::kHard ? "hard" : "soft");
      if (std::isfinite(l.t_begin_s)) out += ", from_s: " + Num(l.t_begin_s);
      if (std::isfinite(l.t_end_s)) out += ", to_s: " + Num(l.t_end_s);
      if (l.angle_rad != 0.0) out += ", angle_deg: " + Num(l.angle_rad * 180.0 / M_PI);
      out += "}\n";
    }
  }
  return out;
}

}  // namespace kinefit
