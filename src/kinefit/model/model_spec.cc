#include "kinefit/model/model_spec.h"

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

  // Each segment has at most one parent joint; exactly one segment (the root) has none.
  std::vector<int> parent_joint_of(spec.segments.size(), -1);
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    const JointSpec& js = spec.joints[j];
    if (js.type != "ball") {
      Fail(js.at, "joint '" + js.name + "': unknown joint type '" + js.type + "' (supported: ball)");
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

  // Order segments parents first (depth first, siblings in file order).
  std::vector<std::vector<int>> children_joints(spec.segments.size());
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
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
  m.segments_.resize(order.size());
  // Joints are stored in the order of their child segments, so joint k's child is k+1.
  for (std::size_t k = 1; k < order.size(); ++k) {
    const JointSpec& js = spec.joints[parent_joint_of[order[k]]];
    Joint joint;
    joint.name = js.name;
    joint.type = JointType::kBall;
    joint.parent = model_index[spec_segment[js.parent]];
    joint.child = static_cast<int>(k);
    joint.X_parent_jointP = CheckedPose(js.X_parent_jointP, js.at, "joint '" + js.name + "' parent frame");
    joint.X_child_jointC = CheckedPose(js.X_child_jointC, js.at, "joint '" + js.name + "' child frame");
    joint.X_jointC_child = joint.X_child_jointC.Inverse();
    joint.velocity_offset = m.num_dof_;
    m.num_dof_ += JointDof(joint.type);
    m.joints_.push_back(joint);
  }
  for (std::size_t k = 0; k < order.size(); ++k) {
    const SegmentSpec& ss = spec.segments[order[k]];
    Segment& seg = m.segments_[k];
    seg.name = ss.name;
    seg.parent_joint = k == 0 ? -1 : static_cast<int>(k) - 1;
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
    if (!ss.length_m && !seg.child_joints.empty() && seg.length_m <= 0.0) {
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

  std::vector<std::string> joint_names;
  for (const auto& j : m.joints_) joint_names.push_back(j.name);
  for (const LockSpec& ls : spec.locks) {
    JointLock lock;
    lock.joint = m.FindJoint(ls.joint);
    if (lock.joint < 0) Fail(ls.at, "lock on an " + UnknownName("joint", ls.joint, joint_names));
    if (ls.axis < 1 || ls.axis > 3) Fail(ls.at, "lock on joint '" + ls.joint + "': axis must be 1, 2 or 3, got " + std::to_string(ls.axis));
    lock.axis = ls.axis - 1;
    if (!std::isfinite(ls.stiffness) || ls.stiffness <= 0.0) {
      Fail(ls.at, "lock on joint '" + ls.joint + "': stiffness must be positive, got " + std::to_string(ls.stiffness));
    }
    lock.stiffness = ls.stiffness;
    if (ls.mode == "soft") lock.mode = LockMode::kSoft;
    else if (ls.mode == "hard") lock.mode = LockMode::kHard;
    else Fail(ls.at, "lock on joint '" + ls.joint + "': mode must be soft or hard, got '" + ls.mode + "'");
    if (!(ls.t_begin_s <= ls.t_end_s)) Fail(ls.at, "lock on joint '" + ls.joint + "': the time interval is empty");
    lock.t_begin_s = ls.t_begin_s;
    lock.t_end_s = ls.t_end_s;
    if (!std::isfinite(ls.angle_rad)) Fail(ls.at, "lock on joint '" + ls.joint + "': angle is not finite");
    lock.angle_rad = ls.angle_rad;
    m.locks_.push_back(lock);
  }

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

Model BuildModel(const ModelSpec& spec) { return ModelBuilderAccess::Build(spec); }

ModelSpec ToSpec(const Model& model) {
  ModelSpec spec;
  spec.name = model.name();
  for (const Segment& s : model.segments()) {
    SegmentSpec ss;
    ss.name = s.name;
    if (s.length_m > 0.0) ss.length_m = s.length_m;
    spec.segments.push_back(ss);
  }
  for (const Joint& j : model.joints()) {
    JointSpec js;
    js.name = j.name;
    js.type = std::string(ToString(j.type));
    js.parent = model.segments()[j.parent].name;
    js.child = model.segments()[j.child].name;
    js.X_parent_jointP = j.X_parent_jointP;
    js.X_child_jointC = j.X_child_jointC;
    spec.joints.push_back(js);
  }
  for (const Sensor& s : model.sensors()) {
    spec.sensors.push_back({s.name, std::string(ToString(s.kind)), model.segments()[s.segment].name, s.X_segment_sensor, {}});
  }
  for (const JointLock& l : model.locks()) {
    LockSpec ls;
    ls.joint = model.joints()[l.joint].name;
    ls.axis = l.axis + 1;
    ls.stiffness = l.stiffness;
    ls.mode = l.mode == LockMode::kHard ? "hard" : "soft";
    ls.t_begin_s = l.t_begin_s;
    ls.t_end_s = l.t_end_s;
    ls.angle_rad = l.angle_rad;
    spec.locks.push_back(ls);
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
    for (int j : model.segments()[s].child_joints) spec.joints[j].X_parent_jointP.p *= f;
    for (int i : model.SensorsOn(s)) spec.sensors[i].X_segment_sensor.p *= f;
  }
  return BuildModel(spec);
}

Model WithSensors(const Model& model, const std::vector<SensorSpec>& sensors) {
  ModelSpec spec = ToSpec(model);
  spec.sensors = sensors;
  return BuildModel(spec);
}

Model WithLocks(const Model& model, const std::vector<LockSpec>& locks) {
  ModelSpec spec = ToSpec(model);
  spec.locks.insert(spec.locks.end(), locks.begin(), locks.end());
  return BuildModel(spec);
}

}  // namespace kinefit
