#include "kinefit/model/model_spec.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/math/so3.h"

namespace kinefit {

std::string SourceRef::Prefix() const {
  if (file.empty()) return line > 0 ? "line " + std::to_string(line) + ": " : "";
  if (line > 0) return file + ":" + std::to_string(line) + ": ";
  return file + ": ";
}

class ModelBuilderAccess {
 public:
  static Model Build(const ModelSpec& spec);

 private:
  friend class JointBuilder;
  static void BuildCouplers(const ModelSpec& spec, Model& m);
  static void BuildLocks(const ModelSpec& spec, Model& m);
};

namespace {

// Rotations in files are typed by hand: accept 1e-6 of rounding, then snap exactly.
constexpr double kRotationTolerance = 1e-6;

[[noreturn]] void Fail(const SourceRef& at, const std::string& message) { throw InputError(at.Prefix() + message); }

Pose CheckedPose(const Pose& X, const SourceRef& at, const std::string& what) {
  if (!X.p.allFinite()) Fail(at, what + ": position is not finite");
  if (!IsRotation(X.R, kRotationTolerance)) {
    Fail(at, what + ": rotation is not orthonormal with determinant +1 (|RᵀR − I| must be < 1e-6); "
                    "write the rows of a rotation matrix or use bryant_deg");
  }
  return {Orthonormalize(X.R), X.p};
}

template <typename T>
void CheckUniqueNames(const std::vector<T>& items, const std::string& what) {
  std::map<std::string, const SourceRef*> seen;
  for (const auto& item : items) {
    if (item.name.empty()) Fail(item.at, what + " without a name");
    auto [it, inserted] = seen.emplace(item.name, &item.at);
    if (!inserted) {
      Fail(item.at, "duplicate " + what + " name '" + item.name + "' (first defined at " +
                        (it->second->line > 0 ? "line " + std::to_string(it->second->line) : "an earlier entry") +
                        ")");
    }
  }
}

std::string UnknownName(const std::string& what, const std::string& name, const std::vector<std::string>& known) {
  std::string msg = "unknown " + what + " '" + name + "'";
  const auto close = CloseMatches(name, known);
  if (!close.empty()) msg += "; did you mean " + Join(close, " or ") + "?";
  else msg += "; known: " + Join(known);
  return msg;
}

}  // namespace

namespace {

bool IsWorldName(const std::string& name) { return name.empty() || name == "world" || name == "ground"; }

Vec3 CheckedAxis(const Vec3& a, const SourceRef& at, const std::string& what) {
  if (!a.allFinite() || a.norm() < 1e-9) Fail(at, what + ": the axis must be a nonzero vector");
  return a.normalized();
}

// A unit vector orthogonal to `a` (a spare axis for a constant, unused rotation).
Vec3 Orthogonal(const Vec3& a) {
  const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(t).normalized();
}

// How many coordinates each type has and which are translations (the rest are angles).
struct TypeLayout {
  int num_coordinates;
  std::vector<bool> is_translation;
  int num_axes;  // axes a file may give (revolute/prismatic 1, universal 2, gimbal 3)
};

TypeLayout LayoutOf(JointType t) {
  switch (t) {
    case JointType::kWeld: return {0, {}, 0};
    case JointType::kRevolute: return {1, {false}, 1};
    case JointType::kPrismatic: return {1, {true}, 1};
    case JointType::kUniversal: return {2, {false, false}, 2};
    case JointType::kGimbal: return {3, {false, false, false}, 3};
    case JointType::kBall: return {3, {false, false, false}, 0};
    case JointType::kFree: return {6, {true, true, true, false, false, false}, 0};
    case JointType::kPlanar: return {3, {false, true, true}, 0};
    case JointType::kCustom: return {-1, {}, 0};
  }
  return {0, {}, 0};
}

}  // namespace

// Turns JointSpecs into Joints, Coordinates and the transform axes; owns the name tables.
class JointBuilder {
 public:
  explicit JointBuilder(Model& m) : m_(m) {}

  Joint Build(const JointSpec& js, int joint_index) {
    Joint joint;
    joint.name = js.name;
    const auto type = ParseJointType(js.type);
    if (!type) {
      Fail(js.at, "joint '" + js.name + "': unknown joint type '" + js.type +
                      "' (supported: weld, revolute, prismatic, universal, gimbal, ball, free, planar, custom)");
    }
    joint.type = *type;
    joint.X_parent_jointP = CheckedPose(js.X_parent_jointP, js.at, "joint '" + js.name + "' parent frame");
    joint.X_child_jointC = CheckedPose(js.X_child_jointC, js.at, "joint '" + js.name + "' child frame");
    joint.X_jointC_child = joint.X_child_jointC.Inverse();
    joint.has_rotation_matrix = joint.type == JointType::kBall || joint.type == JointType::kFree;
    if (joint.type == JointType::kCustom) {
      BuildCustom(js, joint_index, joint);
    } else {
      BuildStandard(js, joint_index, joint);
    }
    joint.velocity_offset = m_.num_dof_;
    joint.num_velocities = joint.type == JointType::kBall ? 3
                           : joint.type == JointType::kFree ? 6
                                                            : static_cast<int>(joint.velocity_coordinates.size());
    m_.num_dof_ += joint.num_velocities;
    return joint;
  }

 private:
  int AddCoordinate(const JointSpec& js, int joint_index, int k, const CoordinateSpec* cs, bool translation,
                    bool derived) {
    Coordinate c;
    c.name = cs && !cs->name.empty() ? cs->name : js.name + "_" + std::to_string(k + 1);
    c.joint = joint_index;
    c.index_in_joint = k;
    c.derived = derived;
    c.unit = translation ? CoordinateUnit::kMetre : CoordinateUnit::kRadian;
    const SourceRef& at = cs ? cs->at : js.at;
    if (cs) {
      if (!cs->unit.empty() && cs->unit != std::string(ToString(c.unit))) {
        Fail(at, "coordinate '" + c.name + "' of joint '" + js.name + "' (" + js.type + ") is " +
                     std::string(ToString(c.unit)) + ", not " + cs->unit);
      }
      if (!std::isfinite(cs->default_value)) Fail(at, "coordinate '" + c.name + "': default value is not finite");
      c.default_value = cs->default_value;
      if (cs->range_min) c.range_min = *cs->range_min;
      if (cs->range_max) c.range_max = *cs->range_max;
      if (std::isnan(c.range_min) || std::isnan(c.range_max) || !(c.range_min <= c.range_max)) {
        Fail(at, "coordinate '" + c.name + "': range must be two numbers, the lower first");
      }
      c.clamped = cs->clamped;
      c.locked = cs->locked;
    }
    if (!derived) c.q_index = m_.num_q_++;
    if (m_.FindCoordinate(c.name) >= 0) Fail(at, "duplicate coordinate name '" + c.name + "'");
    m_.coordinates_.push_back(c);
    return static_cast<int>(m_.coordinates_.size()) - 1;
  }

  void BuildStandard(const JointSpec& js, int joint_index, Joint& joint) {
    const TypeLayout layout = LayoutOf(joint.type);
    if (!js.transform.empty()) Fail(js.at, "joint '" + js.name + "': only custom joints take transform axes");
    if (!js.coordinates.empty() && static_cast<int>(js.coordinates.size()) != layout.num_coordinates) {
      Fail(js.at, "joint '" + js.name + "': a " + js.type + " joint has " + std::to_string(layout.num_coordinates) +
                      " coordinates, got " + std::to_string(js.coordinates.size()));
    }
    if (!js.axes.empty() && static_cast<int>(js.axes.size()) != layout.num_axes) {
      Fail(js.at, "joint '" + js.name + "': a " + js.type + " joint takes " + std::to_string(layout.num_axes) +
                      " axes, got " + std::to_string(js.axes.size()));
    }
    for (int k = 0; k < layout.num_coordinates; ++k) {
      const CoordinateSpec* cs = js.coordinates.empty() ? nullptr : &js.coordinates[static_cast<std::size_t>(k)];
      const bool derived = joint.has_rotation_matrix && !layout.is_translation[static_cast<std::size_t>(k)];
      joint.coordinates.push_back(AddCoordinate(js, joint_index, k, cs, layout.is_translation[static_cast<std::size_t>(k)], derived));
    }
    auto axis = [&](int k, const Vec3& fallback) {
      return js.axes.empty() ? fallback
                             : CheckedAxis(js.axes[static_cast<std::size_t>(k)], js.at, "joint '" + js.name + "'");
    };
    auto drive = [&](int slot, const Vec3& a, int coordinate_k) {
      TransformAxis& t = joint.transform[static_cast<std::size_t>(slot)];
      t.axis = a;
      t.function = Function::Identity();
      t.coordinates = {joint.coordinates[static_cast<std::size_t>(coordinate_k)]};
    };
    // Unused slots: constant 0 about/along a spare axis.
    joint.transform[0].axis = Vec3::UnitX();
    joint.transform[1].axis = Vec3::UnitY();
    joint.transform[2].axis = Vec3::UnitZ();
    for (int i = 0; i < 3; ++i) joint.transform[static_cast<std::size_t>(3 + i)].axis = Vec3::Unit(i);
    switch (joint.type) {
      case JointType::kRevolute: {
        const Vec3 a = axis(0, Vec3::UnitZ());
        drive(0, a, 0);
        joint.transform[1].axis = Orthogonal(a);
        joint.transform[2].axis = a.cross(joint.transform[1].axis);
        break;
      }
      case JointType::kPrismatic: drive(3, axis(0, Vec3::UnitX()), 0); break;
      case JointType::kUniversal:
        drive(0, axis(0, Vec3::UnitX()), 0);
        drive(1, axis(1, Vec3::UnitY()), 1);
        break;
      case JointType::kGimbal:
        for (int k = 0; k < 3; ++k) drive(k, axis(k, Vec3::Unit(k)), k);
        break;
      case JointType::kPlanar:
        drive(0, Vec3::UnitZ(), 0);
        drive(3, Vec3::UnitX(), 1);
        drive(4, Vec3::UnitY(), 2);
        break;
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) drive(3 + k, Vec3::Unit(k), k);
        break;
      default: break;
    }
    for (int c : joint.coordinates) {
      if (!m_.coordinates_[static_cast<std::size_t>(c)].derived) joint.velocity_coordinates.push_back(c);
    }
  }

  void BuildCustom(const JointSpec& js, int joint_index, Joint& joint) {
    if (js.transform.size() != 6) {
      Fail(js.at, "custom joint '" + js.name + "': needs 6 transform axes (rotation1..3, translation1..3), got " +
                      std::to_string(js.transform.size()));
    }
    if (!js.axes.empty()) Fail(js.at, "custom joint '" + js.name + "': give axes inside its transform axes");
    // Coordinates: the listed ones, in order, then any a transform axis names that the list lacks.
    std::vector<std::string> names;
    for (const CoordinateSpec& cs : js.coordinates) names.push_back(cs.name);
    for (const TransformAxisSpec& t : js.transform) {
      for (const std::string& n : t.coordinates) {
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      }
    }
    for (std::size_t k = 0; k < names.size(); ++k) {
      bool drives_rotation = false;
      for (int i = 0; i < 3; ++i) {
        const auto& c = js.transform[static_cast<std::size_t>(i)].coordinates;
        drives_rotation = drives_rotation || std::find(c.begin(), c.end(), names[k]) != c.end();
      }
      const CoordinateSpec* cs = k < js.coordinates.size() ? &js.coordinates[k] : nullptr;
      CoordinateSpec named;
      if (!cs) {
        named.name = names[k];
        cs = &named;
      }
      const bool translation = cs->unit.empty() ? !drives_rotation : cs->unit == "m";
      if (!cs->unit.empty() && cs->unit != "m" && cs->unit != "rad") {
        Fail(cs->at, "coordinate '" + cs->name + "': unit must be rad or m, got '" + cs->unit + "'");
      }
      CoordinateSpec unit_free = *cs;
      unit_free.unit.clear();
      joint.coordinates.push_back(AddCoordinate(js, joint_index, static_cast<int>(k), &unit_free, translation, false));
    }
    for (std::size_t i = 0; i < 6; ++i) {
      const TransformAxisSpec& ts = js.transform[i];
      TransformAxis& t = joint.transform[i];
      const std::string what = "custom joint '" + js.name + "' " + (i < 3 ? "rotation" : "translation") +
                               std::to_string(i % 3 + 1);
      t.axis = CheckedAxis(ts.axis, js.at, what);
      for (const std::string& n : ts.coordinates) t.coordinates.push_back(m_.FindCoordinate(n));
      if (ts.function) {
        t.function = *ts.function;
      } else if (ts.coordinates.size() == 1) {
        t.function = Function::Identity();
      } else if (ts.coordinates.empty()) {
        t.function = Function::Constant(0.0);
      } else {
        Fail(js.at, what + ": several coordinates need a function of several arguments");
      }
      if (t.function.num_arguments() != static_cast<int>(t.coordinates.size()) && !t.function.IsConstant()) {
        Fail(js.at, what + ": its function takes " + std::to_string(t.function.num_arguments()) +
                        " arguments but the axis names " + std::to_string(t.coordinates.size()) + " coordinates");
      }
      if (t.function.IsConstant()) t.coordinates.clear();
      if (t.coordinates.size() > kMaxAxisArguments) {
        Fail(js.at, what + ": at most " + std::to_string(kMaxAxisArguments) + " coordinates may drive one axis");
      }
    }
    joint.velocity_coordinates = joint.coordinates;
  }

  Model& m_;
};

Model ModelBuilderAccess::Build(const ModelSpec& spec) {
  CheckUniqueNames(spec.segments, "segment");
  CheckUniqueNames(spec.joints, "joint");
  CheckUniqueNames(spec.sensors, "sensor");
  if (spec.segments.empty()) Fail(spec.at, "the model has no segments");

  std::vector<std::string> segment_names;
  std::map<std::string, int> spec_segment;  // name → index in spec.segments
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    segment_names.push_back(spec.segments[i].name);
    spec_segment[spec.segments[i].name] = static_cast<int>(i);
  }
  auto find_spec_segment = [&](const std::string& name, const SourceRef& at, const std::string& role) {
    auto it = spec_segment.find(name);
    if (it == spec_segment.end()) Fail(at, UnknownName(role + " segment", name, segment_names));
    return it->second;
  };

  // A joint from the world is the root joint; each segment has at most one parent joint;
  // exactly one segment (the root) has none among the others.
  const JointSpec* root_spec = nullptr;
  std::vector<int> parent_joint_of(spec.segments.size(), -1);
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    const JointSpec& js = spec.joints[j];
    if (IsWorldName(js.parent) && !spec_segment.count(js.parent)) {
      if (root_spec) {
        Fail(js.at, "joint '" + js.name + "': a second joint from the world (the first is '" + root_spec->name +
                        "'); only the root segment joins the world");
      }
      root_spec = &js;
      find_spec_segment(js.child, js.at, "child");
      continue;
    }
    const int p = find_spec_segment(js.parent, js.at, "parent");
    const int c = find_spec_segment(js.child, js.at, "child");
    if (p == c) Fail(js.at, "joint '" + js.name + "' connects segment '" + js.parent + "' to itself");
    if (parent_joint_of[c] >= 0) {
      Fail(js.at, "segment '" + js.child + "' already has a parent (joint '" + spec.joints[parent_joint_of[c]].name +
                      "'); a model is a tree, so each segment has at most one parent joint");
    }
    parent_joint_of[c] = static_cast<int>(j);
  }
  std::vector<int> roots;
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    if (parent_joint_of[i] < 0) roots.push_back(static_cast<int>(i));
  }
  if (roots.empty()) {
    Fail(spec.joints.front().at, "the joints form a cycle: every segment has a parent, so there is no root");
  }
  if (roots.size() > 1) {
    std::vector<std::string> names;
    for (int r : roots) names.push_back(spec.segments[r].name);
    Fail(spec.segments[roots[1]].at, "the model has " + std::to_string(roots.size()) +
                                         " segments without a parent joint (" + Join(names) +
                                         "); exactly one, the root, may have none");
  }
  if (root_spec && spec_segment[root_spec->child] != roots[0]) {
    Fail(root_spec->at, "joint '" + root_spec->name + "' joins segment '" + root_spec->child +
                            "' to the world, but that segment has a parent joint; the world joins the root '" +
                            spec.segments[roots[0]].name + "'");
  }

  // Order segments parents first (depth first, siblings in file order).
  std::vector<std::vector<int>> children_joints(spec.segments.size());
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    if (&spec.joints[j] == root_spec) continue;
    children_joints[spec_segment[spec.joints[j].parent]].push_back(static_cast<int>(j));
  }
  std::vector<int> order;           // spec segment indices in model order
  std::vector<int> model_index(spec.segments.size(), -1);
  std::vector<int> stack{roots[0]};
  while (!stack.empty()) {
    const int s = stack.back();
    stack.pop_back();
    model_index[s] = static_cast<int>(order.size());
    order.push_back(s);
    const auto& cj = children_joints[s];
    for (auto it = cj.rbegin(); it != cj.rend(); ++it) stack.push_back(spec_segment[spec.joints[*it].child]);
  }
  if (order.size() != spec.segments.size()) {
    std::vector<std::string> cyclic;
    for (std::size_t i = 0; i < spec.segments.size(); ++i) {
      if (model_index[i] < 0) cyclic.push_back(spec.segments[i].name);
    }
    const int first = spec_segment[cyclic.front()];
    Fail(spec.joints[parent_joint_of[first]].at,
         "the joints form a cycle through segments " + Join(cyclic) + ", which cannot be reached from the root '" +
             spec.segments[roots[0]].name + "'");
  }

  Model m;
  m.name_ = spec.name;
  m.num_dof_ = 0;
  m.segments_.resize(order.size());
  JointBuilder joints(m);
  {
    JointSpec free_root;
    if (!root_spec) {
      const std::string& r = spec.segments[order[0]].name;
      free_root.name = "ground_" + r;
      free_root.type = "free";
      free_root.child = r;
      for (const char* suffix : {"_tx", "_ty", "_tz", "_1", "_2", "_3"}) {
        CoordinateSpec c;
        c.name = r + suffix;
        free_root.coordinates.push_back(c);
      }
      free_root.at = spec.at;
    }
    m.root_joint_ = joints.Build(root_spec ? *root_spec : free_root, kRootJoint);
    m.root_joint_.child = 0;
  }
  // Joints are stored in the order of their child segments, so joint k's child is k+1.
  for (std::size_t k = 1; k < order.size(); ++k) {
    const JointSpec& js = spec.joints[parent_joint_of[order[k]]];
    Joint joint = joints.Build(js, static_cast<int>(k) - 1);
    joint.parent = model_index[spec_segment[js.parent]];
    joint.child = static_cast<int>(k);
    m.joints_.push_back(joint);
  }
  const Joint& rj = m.root_joint_;
  m.ball_model_ = rj.type == JointType::kFree && rj.X_parent_jointP.p.isZero(0) && rj.X_parent_jointP.R.isIdentity(0) &&
                  rj.X_child_jointC.p.isZero(0) && rj.X_child_jointC.R.isIdentity(0);
  for (const Joint& j : m.joints_) m.ball_model_ = m.ball_model_ && j.type == JointType::kBall;
  for (const Coordinate& c : m.coordinates_) m.ball_model_ = m.ball_model_ && !c.locked && !c.clamped;

  for (std::size_t k = 0; k < order.size(); ++k) {
    const SegmentSpec& ss = spec.segments[order[k]];
    Segment& seg = m.segments_[k];
    seg.name = ss.name;
    seg.parent_joint = k == 0 ? -1 : static_cast<int>(k) - 1;
    if (ss.R_segment_anatomical) {
      seg.R_segment_anatomical = CheckedPose({*ss.R_segment_anatomical, Vec3::Zero()}, ss.at, "segment '" + ss.name + "' anatomical frame").R;
    }
  }
  for (std::size_t j = 0; j < m.joints_.size(); ++j) m.segments_[m.joints_[j].parent].child_joints.push_back(static_cast<int>(j));

  for (std::size_t k = 0; k < order.size(); ++k) {
    const SegmentSpec& ss = spec.segments[order[k]];
    Segment& seg = m.segments_[k];
    if (ss.length_m) {
      if (!std::isfinite(*ss.length_m) || *ss.length_m <= 0.0) {
        Fail(ss.at, "segment '" + ss.name + "': length must be a positive number of metres, got " +
                        std::to_string(*ss.length_m));
      }
      seg.length_m = *ss.length_m;
    } else if (seg.child_joints.size() == 1) {
      seg.length_m = (m.joints_[seg.child_joints[0]].X_parent_jointP.p -
                      (seg.parent_joint >= 0 ? m.joints_[seg.parent_joint].X_child_jointC.p : Vec3::Zero()))
                         .norm();
    } else if (seg.child_joints.size() >= 2) {
      seg.length_m =
          (m.joints_[seg.child_joints[0]].X_parent_jointP.p - m.joints_[seg.child_joints[1]].X_parent_jointP.p).norm();
    }
    // Only ball models need a length (scaling, calibration); a general model's joints may coincide.
    if (m.ball_model_ && !ss.length_m && !seg.child_joints.empty() && seg.length_m <= 0.0) {
      Fail(ss.at, "segment '" + ss.name + "' has zero length: its joints are at the same point");
    }
  }

  for (const SensorSpec& sp : spec.sensors) {
    Sensor s;
    s.name = sp.name;
    const auto kind = ParseSensorKind(sp.kind);
    if (!kind) {
      Fail(sp.at, "sensor '" + sp.name + "': unknown sensor type '" + sp.kind +
                      "' (expected position, orientation or combined)");
    }
    s.kind = *kind;
    auto it = spec_segment.find(sp.segment);
    if (it == spec_segment.end()) Fail(sp.at, "sensor '" + sp.name + "' is on an " + UnknownName("segment", sp.segment, segment_names));
    s.segment = model_index[it->second];
    s.X_segment_sensor = CheckedPose(sp.X_segment_sensor, sp.at, "sensor '" + sp.name + "'");
    m.sensors_.push_back(s);
  }

  BuildCouplers(spec, m);
  BuildLocks(spec, m);

  m.joint_paths_.resize(m.segments_.size());
  for (std::size_t k = 1; k < m.segments_.size(); ++k) {
    const int j = m.segments_[k].parent_joint;
    m.joint_paths_[k] = m.joint_paths_[m.joints_[j].parent];
    m.joint_paths_[k].push_back(j);
  }
  m.sensors_on_.resize(m.segments_.size());
  for (std::size_t i = 0; i < m.sensors_.size(); ++i) m.sensors_on_[m.sensors_[i].segment].push_back(static_cast<int>(i));
  return m;
}

namespace {
std::vector<std::string> CoordinateNames(const Model& m) {
  std::vector<std::string> names;
  for (const Coordinate& c : m.coordinates()) names.push_back(c.name);
  return names;
}
}  // namespace

void ModelBuilderAccess::BuildCouplers(const ModelSpec& spec, Model& m) {
  auto scalar = [&](const std::string& name, const SourceRef& at, const std::string& what) {
    const int c = m.FindCoordinate(name);
    if (c < 0) Fail(at, what + ": " + UnknownName("coordinate", name, CoordinateNames(m)));
    if (m.coordinates_[static_cast<std::size_t>(c)].derived) {
      Fail(at, what + ": coordinate '" + name + "' is an angle of a ball joint's rotation; couplers join scalar "
                      "coordinates (revolute, prismatic, custom, …)");
    }
    return c;
  };
  for (const CouplerSpec& cs : spec.couplers) {
    const std::string what = "coupler '" + cs.name + "'";
    Coupler k;
    k.name = cs.name;
    k.dependent = scalar(cs.dependent, cs.at, what);
    for (const std::string& n : cs.independent) k.independent.push_back(scalar(n, cs.at, what));
    if (k.independent.empty()) Fail(cs.at, what + ": names no independent coordinate");
    if (k.independent.size() > kMaxAxisArguments) {
      Fail(cs.at, what + ": at most " + std::to_string(kMaxAxisArguments) + " independent coordinates");
    }
    if (cs.function.num_arguments() != static_cast<int>(k.independent.size()) && !cs.function.IsConstant()) {
      Fail(cs.at, what + ": its function takes " + std::to_string(cs.function.num_arguments()) + " arguments but " +
                      std::to_string(k.independent.size()) + " independent coordinates are named");
    }
    k.function = cs.function;
    Coordinate& dep = m.coordinates_[static_cast<std::size_t>(k.dependent)];
    if (dep.coupler >= 0) Fail(cs.at, what + ": coordinate '" + dep.name + "' is already coupled");
    dep.coupler = static_cast<int>(m.couplers_.size());
    m.couplers_.push_back(k);
  }
  for (const Coupler& k : m.couplers_) {
    for (int i : k.independent) {
      if (m.coordinates_[static_cast<std::size_t>(i)].coupler >= 0) {
        Fail(spec.at, "coupler '" + k.name + "': its independent coordinate '" + m.coordinates_[static_cast<std::size_t>(i)].name +
                          "' is itself coupled; chains of couplers are not supported (couple both to the first)");
      }
    }
  }
  if (!m.couplers_.empty()) m.ball_model_ = false;
}

void ModelBuilderAccess::BuildLocks(const ModelSpec& spec, Model& m) {
  std::vector<std::string> joint_names;
  for (const auto& j : m.joints_) joint_names.push_back(j.name);
  joint_names.push_back(m.root_joint_.name);
  for (const LockSpec& ls : spec.locks) {
    JointLock lock;
    const std::string what = "lock on " + (ls.coordinate.empty() ? "joint '" + ls.joint + "'" : "coordinate '" + ls.coordinate + "'");
    if (!ls.coordinate.empty()) {
      lock.coordinate = m.FindCoordinate(ls.coordinate);
      if (lock.coordinate < 0) Fail(ls.at, "lock on an " + UnknownName("coordinate", ls.coordinate, CoordinateNames(m)));
    } else {
      const int j = ls.joint == m.root_joint_.name ? kRootJoint : m.FindJoint(ls.joint);
      if (j == -1) Fail(ls.at, "lock on an " + UnknownName("joint", ls.joint, joint_names));
      const Joint& joint = m.joint(j);
      const int n = static_cast<int>(joint.coordinates.size());
      if (ls.axis < 1 || ls.axis > n) {
        const std::string range = n == 3 ? "1, 2 or 3" : n == 0 ? "none (the joint has no coordinates)" : "1.." + std::to_string(n);
        Fail(ls.at, what + ": axis must be " + range + ", got " + std::to_string(ls.axis));
      }
      lock.coordinate = joint.coordinates[static_cast<std::size_t>(ls.axis - 1)];
    }
    const Coordinate& c = m.coordinates_[static_cast<std::size_t>(lock.coordinate)];
    lock.joint = c.joint;
    lock.axis = c.index_in_joint;
    if (m.joint(c.joint).type == JointType::kFree && c.derived) lock.axis = c.index_in_joint - 3;
    if (c.coupler >= 0) Fail(ls.at, what + ": coordinate '" + c.name + "' follows a coupler; lock its independent coordinate");
    if (!std::isfinite(ls.stiffness) || ls.stiffness <= 0.0) {
      Fail(ls.at, what + ": stiffness must be positive, got " + std::to_string(ls.stiffness));
    }
    lock.stiffness = ls.stiffness;
    if (ls.mode == "soft") lock.mode = LockMode::kSoft;
    else if (ls.mode == "hard") lock.mode = LockMode::kHard;
    else Fail(ls.at, what + ": mode must be soft or hard, got '" + ls.mode + "'");
    if (!(ls.t_begin_s <= ls.t_end_s)) Fail(ls.at, what + ": the time interval is empty");
    lock.t_begin_s = ls.t_begin_s;
    lock.t_end_s = ls.t_end_s;
    if (!std::isfinite(ls.angle_rad)) Fail(ls.at, what + ": the value is not finite");
    lock.angle_rad = ls.angle_rad;
    if (!c.derived) m.ball_model_ = false;
    m.locks_.push_back(lock);
  }
}

Model BuildModel(const ModelSpec& spec) { return ModelBuilderAccess::Build(spec); }

namespace {

JointSpec ToJointSpec(const Model& model, const Joint& j) {
  JointSpec js;
  js.name = j.name;
  js.type = std::string(ToString(j.type));
  js.parent = j.parent >= 0 ? model.segments()[j.parent].name : "world";
  js.child = model.segments()[j.child].name;
  js.X_parent_jointP = j.X_parent_jointP;
  js.X_child_jointC = j.X_child_jointC;
  for (int ci : j.coordinates) {
    const Coordinate& c = model.coordinates()[static_cast<std::size_t>(ci)];
    CoordinateSpec cs;
    cs.name = c.name;
    cs.default_value = c.default_value;
    if (std::isfinite(c.range_min)) cs.range_min = c.range_min;
    if (std::isfinite(c.range_max)) cs.range_max = c.range_max;
    cs.clamped = c.clamped;
    cs.locked = c.locked;
    if (j.type == JointType::kCustom) cs.unit = std::string(ToString(c.unit));
    js.coordinates.push_back(cs);
  }
  switch (j.type) {
    case JointType::kRevolute: js.axes = {j.transform[0].axis}; break;
    case JointType::kPrismatic: js.axes = {j.transform[3].axis}; break;
    case JointType::kUniversal: js.axes = {j.transform[0].axis, j.transform[1].axis}; break;
    case JointType::kGimbal: js.axes = {j.transform[0].axis, j.transform[1].axis, j.transform[2].axis}; break;
    case JointType::kCustom:
      for (const TransformAxis& t : j.transform) {
        TransformAxisSpec ts;
        ts.axis = t.axis;
        for (int ci : t.coordinates) ts.coordinates.push_back(model.coordinates()[static_cast<std::size_t>(ci)].name);
        ts.function = t.function;
        js.transform.push_back(ts);
      }
      break;
    default: break;
  }
  return js;
}

// The root joint a spec without one gets (BuildModel's default): no need to write it.
bool IsDefaultRoot(const Model& model) {
  const Joint& r = model.root_joint();
  const std::string& seg = model.segments()[0].name;
  if (r.type != JointType::kFree || r.name != "ground_" + seg || !model.IsBallModel()) return false;
  const char* suffix[] = {"_tx", "_ty", "_tz", "_1", "_2", "_3"};
  for (std::size_t k = 0; k < r.coordinates.size(); ++k) {
    const Coordinate& c = model.coordinates()[static_cast<std::size_t>(r.coordinates[k])];
    if (c.name != seg + suffix[k] || std::isfinite(c.range_min) || std::isfinite(c.range_max) || c.default_value != 0.0) {
      return false;
    }
  }
  return true;
}

}  // namespace

ModelSpec ToSpec(const Model& model) {
  ModelSpec spec;
  spec.name = model.name();
  for (const Segment& s : model.segments()) {
    SegmentSpec ss;
    ss.name = s.name;
    if (s.length_m > 0.0) ss.length_m = s.length_m;
    ss.R_segment_anatomical = s.R_segment_anatomical;
    spec.segments.push_back(ss);
  }
  if (!IsDefaultRoot(model)) spec.joints.push_back(ToJointSpec(model, model.root_joint()));
  for (const Joint& j : model.joints()) spec.joints.push_back(ToJointSpec(model, j));
  for (const Sensor& s : model.sensors()) {
    spec.sensors.push_back({s.name, std::string(ToString(s.kind)), model.segments()[s.segment].name, s.X_segment_sensor, {}});
  }
  for (const JointLock& l : model.locks()) {
    LockSpec ls;
    ls.coordinate = model.coordinates()[static_cast<std::size_t>(l.coordinate)].name;
    ls.stiffness = l.stiffness;
    ls.mode = l.mode == LockMode::kHard ? "hard" : "soft";
    ls.t_begin_s = l.t_begin_s;
    ls.t_end_s = l.t_end_s;
    ls.angle_rad = l.angle_rad;
    spec.locks.push_back(ls);
  }
  for (const Coupler& k : model.couplers()) {
    CouplerSpec cs;
    cs.name = k.name;
    cs.dependent = model.coordinates()[static_cast<std::size_t>(k.dependent)].name;
    for (int i : k.independent) cs.independent.push_back(model.coordinates()[static_cast<std::size_t>(i)].name);
    cs.function = k.function;
    spec.couplers.push_back(cs);
  }
  return spec;
}

Model ScaleSegments(const Model& model, const std::vector<std::pair<std::string, double>>& lengths_m) {
  ModelSpec spec = ToSpec(model);
  for (const auto& [name, length] : lengths_m) {
    const int s = model.FindSegment(name);
    if (s < 0) {
      std::vector<std::string> names;
      for (const auto& seg : model.segments()) names.push_back(seg.name);
      throw InputError(UnknownName("segment", name, names));
    }
    if (!std::isfinite(length) || length <= 0.0) {
      throw InputError("segment '" + name + "': length must be a positive number of metres, got " + std::to_string(length));
    }
    const double old_length = model.segments()[s].length_m;
    if (old_length <= 0.0) throw InputError("segment '" + name + "' has no length to scale");
    const double f = length / old_length;
    spec.segments[s].length_m = length;
    const std::size_t offset = spec.joints.size() - model.joints().size();  // a written root joint comes first
    for (int j : model.segments()[s].child_joints) spec.joints[offset + static_cast<std::size_t>(j)].X_parent_jointP.p *= f;
    for (int i : model.SensorsOn(s)) spec.sensors[i].X_segment_sensor.p *= f;
  }
  return BuildModel(spec);
}

Model WithSensors(const Model& model, const std::vector<SensorSpec>& sensors) {
  ModelSpec spec = ToSpec(model);
  spec.sensors = sensors;
  return BuildModel(spec);
}

Model WithAnatomicalFrames(const Model& model, const std::vector<std::pair<int, Mat3>>& R_segment_anatomical) {
  ModelSpec spec = ToSpec(model);
  for (const auto& [segment, R] : R_segment_anatomical) spec.segments[static_cast<std::size_t>(segment)].R_segment_anatomical = R;
  return BuildModel(spec);
}

Model WithLocks(const Model& model, const std::vector<LockSpec>& locks) {
  ModelSpec spec = ToSpec(model);
  spec.locks.insert(spec.locks.end(), locks.begin(), locks.end());
  return BuildModel(spec);
}

}  // namespace kinefit
