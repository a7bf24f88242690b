#include "kinefit/opensim/osim_model.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/functions.h"
#include "kinefit/opensim/xml.h"

namespace kinefit::opensim {

std::string_view ToString(MotionType m) {
  switch (m) {
    case MotionType::kRotational: return "rotational";
    case MotionType::kTranslational: return "translational";
    case MotionType::kCoupled: return "coupled";
  }
  return "?";
}

const OsimCoordinate* OsimModel::FindCoordinate(std::string_view name) const {
  for (const auto& c : coordinates) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

const OsimFrame* OsimModel::FindFrame(std::string_view name) const {
  for (const auto& f : frames) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

namespace {

using internal::XmlFile;
using pugi::xml_node;

constexpr const char* kGround = "ground";

// OpenSim joint types kinefit represents, with the kinefit type, the number of
// coordinates and the motion type of each (OpenSim's order). CustomJoint is apart.
struct JointKind {
  std::string_view osim, kinefit;
  std::vector<MotionType> motions;
  std::vector<Vec3> axes;  // explicit, so kinefit's defaults never matter
};

const std::vector<JointKind>& JointKinds() {
  using M = MotionType;
  static const std::vector<JointKind> kinds = {
      {"WeldJoint", "weld", {}, {}},
      {"PinJoint", "revolute", {M::kRotational}, {Vec3::UnitZ()}},
      {"SliderJoint", "prismatic", {M::kTranslational}, {Vec3::UnitX()}},
      {"UniversalJoint", "universal", {M::kRotational, M::kRotational}, {Vec3::UnitX(), Vec3::UnitY()}},
      {"GimbalJoint", "gimbal", {M::kRotational, M::kRotational, M::kRotational},
       {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()}},
      {"BallJoint", "ball", {M::kRotational, M::kRotational, M::kRotational}, {}},
      {"FreeJoint", "free",
       {M::kRotational, M::kRotational, M::kRotational, M::kTranslational, M::kTranslational, M::kTranslational},
       {}},
      {"PlanarJoint", "planar", {M::kRotational, M::kTranslational, M::kTranslational}, {}},
  };
  return kinds;
}

const JointKind* FindJointKind(std::string_view tag) {
  for (const auto& k : JointKinds()) {
    if (k.osim == tag) return &k;
  }
  return nullptr;
}

bool IsElement(const xml_node& n) { return n.type() == pugi::node_element; }

// kinefit's unit of a coordinate; coupled ones are left to BuildModel (from their axes).
std::string UnitOf(MotionType m) {
  return m == MotionType::kRotational ? "rad" : m == MotionType::kTranslational ? "m" : "";
}

// The element children of a set (<XSet><objects>...</objects></XSet>), or of a list
// property written without <objects>.
std::vector<xml_node> Objects(const xml_node& set) {
  std::vector<xml_node> out;
  const xml_node holder = set.child("objects") ? set.child("objects") : set;
  for (xml_node n : holder.children()) {
    if (IsElement(n) && std::string_view(n.name()) != "groups") out.push_back(n);
  }
  return out;
}

// Orientation properties are body-fixed X-Y-Z Euler angles (OpenSim's BodyRotationSequence).
Pose PoseFrom(const Vec3& translation, const Vec3& orientation_xyz) {
  return {MatrixFromBryant123(orientation_xyz), translation};
}

std::vector<std::string> SplitPath(std::string_view path) {
  std::vector<std::string> out;
  for (std::string_view s : SplitAny(path, "/")) out.emplace_back(s);
  return out;
}

std::string JoinPath(const std::vector<std::string>& segments) {
  std::string out;
  for (const auto& s : segments) out += "/" + s;
  return out.empty() ? "/" : out;
}

struct FrameRef {
  std::string body;  // kGround for ground
  Pose X_body_frame;
};

// A frame of the component tree: a body, ground, or an offset frame on another frame.
struct FrameNode {
  std::string body;         // bodies and ground: their name
  std::string parent_path;  // offset frames: resolved path of the parent
  xml_node parent_socket;   // offset frames: the element naming the parent (for messages)
  Pose X_parent_frame;
  xml_node at;
};

class Reader {
 public:
  explicit Reader(const XmlFile& xml) : xml_(xml), model_node_(xml.object()) {}

  OsimModel Read() {
    if (std::string_view(model_node_.name()) != "Model") {
      xml_.Fail(model_node_, "<" + std::string(model_node_.name()) + "> is not an OpenSim model; expected <Model>");
    }
    out_.file = xml_.file();
    out_.version = xml_.version();
    out_.spec.name = model_node_.attribute("name").value();
    out_.spec.at = At(model_node_);
    ReadGravity();
    CollectFrames(model_node_);
    ReadBodies();
    ReadJoints();
    ReadConstraints();
    ReadMarkers();
    ResolveOffsetFrames();
    SummariseIgnored();
    return std::move(out_);
  }

 private:
  SourceRef At(const xml_node& n) const { return {xml_.file(), xml_.Line(n)}; }

  void ReadGravity() {
    const auto g = xml_.Vector3Of(model_node_, "gravity");
    if (!g) return;
    out_.gravity = *g;
    if (g->norm() > 0) {
      out_.up = -g->normalized();
    } else {
      out_.warnings.push_back(xml_.Where(model_node_.child("gravity")) +
                              ": gravity is zero; the world's up axis stays +y (OpenSim's convention)");
    }
  }

  // --- Component paths and frames -------------------------------------------------

  // OpenSim's component path: the names of the enclosing components below the model
  // (/bodyset/pelvis, /jointset/hip_r/pelvis_offset). A set without a name attribute
  // takes its default name, the lower-case tag (BodySet → bodyset).
  std::string PathOf(const xml_node& node) const {
    std::vector<std::string> segments;
    for (xml_node n = node; n && n != model_node_; n = n.parent()) {
      std::string name = n.attribute("name").value();
      const std::string_view tag = n.name();
      if (name.empty() && tag.size() > 3 && tag.substr(tag.size() - 3) == "Set") {
        name = std::string(tag);
        std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
      }
      if (!name.empty()) segments.push_back(name);
    }
    std::reverse(segments.begin(), segments.end());
    return JoinPath(segments);
  }

  // A socket's path, relative to its owner unless absolute; ".." climbs.
  std::string Resolve(const std::string& owner_path, std::string_view path, const xml_node& at) const {
    std::vector<std::string> segments = path.starts_with("/") ? std::vector<std::string>{} : SplitPath(owner_path);
    for (const auto& s : SplitPath(path)) {
      if (s == ".") continue;
      if (s == "..") {
        if (segments.empty()) xml_.Fail(at, "path '" + std::string(path) + "' climbs above the model");
        segments.pop_back();
      } else {
        segments.push_back(s);
      }
    }
    return JoinPath(segments);
  }

  void CollectFrames(const xml_node& root) {
    frames_["/ground"] = {kGround, "", {}, {}, root.child("Ground")};
    std::function<void(const xml_node&)> walk = [&](const xml_node& n) {
      for (xml_node c : n.children()) {
        if (!IsElement(c)) continue;
        const std::string_view tag = c.name();
        if (tag == "PhysicalOffsetFrame") AddOffsetFrame(c);
        walk(c);
      }
    };
    walk(root);
  }

  void AddOffsetFrame(const xml_node& f) {
    const std::string path = PathOf(f);
    xml_node socket = f.child("socket_parent");
    std::string parent = XmlFile::Text(socket);
    if (parent.empty()) socket = ConnecteeName(f, {"parent"}), parent = XmlFile::Text(socket);
    if (parent.empty()) xml_.Fail(f, "PhysicalOffsetFrame '" + path + "' names no parent; expected <socket_parent>");
    FrameNode node;
    node.parent_path = Resolve(path, parent, socket);  // relative to the frame: ".." is its owner
    node.parent_socket = socket;
    node.X_parent_frame = PoseFrom(xml_.Vector3Of(f, "translation").value_or(Vec3::Zero()),
                                   xml_.Vector3Of(f, "orientation").value_or(Vec3::Zero()));
    node.at = f;
    frames_[path] = node;
    offset_frames_.push_back(f);
  }

  // Format versions 30501–30515 name frames through <connectors>.
  static xml_node ConnecteeName(const xml_node& owner, std::initializer_list<std::string_view> connector_names) {
    for (xml_node c : owner.child("connectors").children()) {
      const std::string_view name = c.attribute("name").value();
      for (auto wanted : connector_names) {
        if (name == wanted) return c.child("connectee_name");
      }
    }
    return {};
  }

  FrameRef ResolveFrame(const std::string& path, const xml_node& at, int depth = 0) const {
    auto it = frames_.find(path);
    if (it == frames_.end()) {
      std::vector<std::string> known;
      for (const auto& [p, unused] : frames_) known.push_back(p);
      const auto close = CloseMatches(path, known);
      xml_.Fail(at, "frame '" + path + "' does not exist in the model" +
                        (close.empty() ? std::string("; expected a body (/bodyset/NAME), /ground or an offset frame")
                                       : "; did you mean " + Join(close, " or ") + "?"));
    }
    const FrameNode& f = it->second;
    if (!f.body.empty()) return {f.body, Pose::Identity()};
    if (depth > 64) xml_.Fail(at, "frame '" + path + "' is part of a cycle of offset frames");
    FrameRef parent = ResolveFrame(f.parent_path, f.parent_socket, depth + 1);
    return {parent.body, parent.X_body_frame * f.X_parent_frame};
  }

  // A name as old files write it (a body name) or a socket path relative to `owner`.
  FrameRef ResolveName(const std::string& owner_path, const xml_node& socket) const {
    const std::string name = XmlFile::Text(socket);
    if (name.empty()) xml_.Fail(socket, "<" + std::string(socket.name()) + "> is empty; expected a frame name");
    const std::string path = Resolve(owner_path, name, socket);
    if (frames_.count(path)) return ResolveFrame(path, socket);
    if (name == ground_name_ || name == kGround) return {kGround, Pose::Identity()};
    if (frames_.count("/bodyset/" + name)) return {name, Pose::Identity()};
    // Like OpenSim for legacy paths: the one frame in the model with that name.
    if (const auto segments = SplitPath(name); !name.starts_with("/") && !segments.empty()) {
      if (const std::string unique = UniqueFrameNamed(segments.back()); !unique.empty()) {
        return ResolveFrame(unique, socket);
      }
    }
    return ResolveFrame(path, socket);
  }

  std::string UniqueFrameNamed(const std::string& name) const {
    std::string found;
    for (const auto& [path, unused] : frames_) {
      if (path.size() > name.size() && path.ends_with("/" + name)) {
        if (!found.empty()) return {};  // ambiguous
        found = path;
      }
    }
    return found;
  }

  // --- Bodies ---------------------------------------------------------------------

  void ReadBodies() {
    xml_node body_set = model_node_.child("BodySet");
    for (xml_node b : Objects(body_set)) {
      const std::string name = b.attribute("name").value();
      if (name.empty()) xml_.Fail(b, "<" + std::string(b.name()) + "> has no name; expected name=\"...\"");
      if (IsOldGround(b)) {
        ground_name_ = name;
        frames_[PathOf(b)] = {kGround, "", {}, {}, b};
        continue;
      }
      frames_[PathOf(b)] = {name, "", {}, {}, b};
      bodies_.push_back(b);
      SegmentSpec segment;
      segment.name = name;
      segment.at = At(b);
      out_.spec.segments.push_back(segment);
    }
  }

  // Before 4.0 ground was the body of the BodySet without a joint (named "ground").
  bool IsOldGround(const xml_node& body) const {
    if (model_node_.child("Ground")) return false;
    const xml_node joint = body.child("Joint");
    const bool has_joint = joint && joint.find_child(IsElement);
    return !has_joint && (std::string_view(body.attribute("name").value()) == kGround || out_.spec.segments.empty());
  }

  // --- Joints ---------------------------------------------------------------------

  void ReadJoints() {
    if (xml_node joint_set = model_node_.child("JointSet")) {
      for (xml_node j : Objects(joint_set)) ReadJoint(j, {});
    }
    for (xml_node b : bodies_) {  // the older layout: each joint inside its child body
      xml_node holder = b.child("Joint");
      xml_node j = holder.find_child(IsElement);
      if (j) {
        ReadJoint(j, b);
      } else if (!model_node_.child("JointSet")) {
        xml_.Fail(b, "body '" + std::string(b.attribute("name").value()) +
                         "' has no joint; expected a joint inside its <Joint> element");
      }
    }
  }

  void ReadJoint(const xml_node& j, const xml_node& enclosing_body) {
    const std::string tag = j.name();
    JointSpec joint;
    joint.name = j.attribute("name").value();
    joint.at = At(j);
    const JointKind* kind = FindJointKind(tag);
    if (!kind && tag != "CustomJoint") {
      xml_.Fail(j, "joint type <" + tag + "> ('" + joint.name +
                       "') is not supported by kinefit; supported: CustomJoint, PinJoint, SliderJoint, "
                       "UniversalJoint, GimbalJoint, BallJoint, FreeJoint, PlanarJoint, WeldJoint (re-express it "
                       "as a CustomJoint, or remove it)");
    }
    if (auto reverse = xml_.BoolOf(j, "reverse"); reverse && *reverse) {
      xml_.Fail(j.child("reverse"), "joint '" + joint.name +
                                        "' is reversed (<reverse>true</reverse>); kinefit needs the parent "
                                        "frame on the parent body: swap parent and child in the file");
    }
    ReadJointFrames(j, enclosing_body, joint);
    if (kind) {
      ReadFixedJoint(j, *kind, joint);
    } else {
      ReadCustomJoint(j, joint);
    }
    out_.spec.joints.push_back(std::move(joint));
  }

  void ReadJointFrames(const xml_node& j, const xml_node& enclosing_body, JointSpec& joint) {
    const std::string joint_path = PathOf(j);
    FrameRef parent, child;
    if (enclosing_body) {
      xml_node parent_body = j.child("parent_body");
      if (!parent_body) xml_.Fail(j, "joint '" + joint.name + "' has no <parent_body>; expected the parent's name");
      parent = ResolveName(joint_path, parent_body);
      child = {enclosing_body.attribute("name").value(), Pose::Identity()};
    } else {
      parent = ResolveName(joint_path, Socket(j, "socket_parent_frame", {"parent_frame", "parent_body"}));
      child = ResolveName(joint_path, Socket(j, "socket_child_frame", {"child_frame", "child_body"}));
    }
    // Location/orientation properties (format < 30505) are joint frames in the bodies.
    const Pose in_parent = PoseFrom(xml_.Vector3Of(j, "location_in_parent").value_or(Vec3::Zero()),
                                    xml_.Vector3Of(j, "orientation_in_parent").value_or(Vec3::Zero()));
    const char* loc = j.child("location_in_child") ? "location_in_child" : "location";
    const char* ori = j.child("orientation_in_child") ? "orientation_in_child" : "orientation";
    const Pose in_child = PoseFrom(xml_.Vector3Of(j, loc).value_or(Vec3::Zero()),
                                   xml_.Vector3Of(j, ori).value_or(Vec3::Zero()));
    if (child.body == kGround) {
      xml_.Fail(j, "joint '" + joint.name +
                       "' has ground as its child frame; kinefit needs ground as a parent: swap parent and child");
    }
    joint.parent = parent.body;
    joint.child = child.body;
    joint.X_parent_jointP = parent.X_body_frame * in_parent;
    joint.X_child_jointC = child.X_body_frame * in_child;
  }

  xml_node Socket(const xml_node& j, const char* socket, std::initializer_list<std::string_view> connectors) const {
    if (xml_node s = j.child(socket)) return s;
    if (xml_node s = ConnecteeName(j, connectors)) return s;
    xml_.Fail(j, "joint '" + std::string(j.attribute("name").value()) + "' has no <" + socket +
                     ">; expected the path of its frame");
  }

  // The <Coordinate> elements of a joint: <coordinates> (4.x) or <CoordinateSet> (older).
  static std::vector<xml_node> CoordinateElements(const xml_node& j) {
    std::vector<xml_node> out;
    const xml_node list = j.child("coordinates") ? j.child("coordinates") : j.child("CoordinateSet");
    for (xml_node c : Objects(list)) {
      if (std::string_view(c.name()) == "Coordinate") out.push_back(c);
    }
    return out;
  }

  CoordinateSpec ReadCoordinate(const xml_node& c, MotionType motion) const {
    CoordinateSpec spec;
    spec.name = c.attribute("name").value();
    spec.unit = UnitOf(motion);
    spec.default_value = xml_.NumberOf(c, "default_value").value_or(0.0);
    if (xml_node r = c.child("range"); r && !XmlFile::Text(r).empty()) {
      const auto range = xml_.Numbers(r, 2);
      if (range[0] > range[1]) xml_.Fail(r, "coordinate '" + spec.name + "': range minimum exceeds its maximum");
      spec.range_min = range[0];
      spec.range_max = range[1];
    }
    spec.clamped = xml_.BoolOf(c, "clamped").value_or(false);
    spec.locked = xml_.BoolOf(c, "locked").value_or(false);
    spec.at = At(c);
    return spec;
  }

  // A coordinate OpenSim creates when the file names fewer than the joint has.
  static CoordinateSpec DefaultCoordinate(const JointSpec& joint, int index, MotionType motion) {
    CoordinateSpec spec;
    spec.name = joint.name + "_coord_" + std::to_string(index);
    spec.unit = UnitOf(motion);
    spec.at = joint.at;
    return spec;
  }

  void AddCoordinate(const JointSpec& joint, const std::string& name, MotionType motion) {
    out_.coordinates.push_back({name, joint.name, motion});
  }

  void ReadFixedJoint(const xml_node& j, const JointKind& kind, JointSpec& joint) {
    joint.type = std::string(kind.kinefit);
    joint.axes = kind.axes;
    const auto elements = CoordinateElements(j);
    if (elements.size() > kind.motions.size()) {
      xml_.Fail(elements[kind.motions.size()], std::string(kind.osim) + " '" + joint.name + "' has " +
                                                   std::to_string(kind.motions.size()) + " coordinate(s), the file lists " +
                                                   std::to_string(elements.size()));
    }
    std::vector<CoordinateSpec> coords;
    for (std::size_t i = 0; i < kind.motions.size(); ++i) {
      coords.push_back(i < elements.size() ? ReadCoordinate(elements[i], kind.motions[i])
                                           : DefaultCoordinate(joint, static_cast<int>(i), kind.motions[i]));
      AddCoordinate(joint, coords.back().name, kind.motions[i]);
    }
    // kinefit orders a free joint's coordinates translations first; OpenSim rotations first.
    if (kind.kinefit == "free") std::rotate(coords.begin(), coords.begin() + 3, coords.end());
    joint.coordinates = std::move(coords);
  }

  void ReadCustomJoint(const xml_node& j, JointSpec& joint) {
    joint.type = "custom";
    xml_node st = j.child("SpatialTransform");
    if (!st) {
      xml_.Fail(j, "CustomJoint '" + joint.name + "' has no <SpatialTransform>; expected six TransformAxis" +
                       (j.child("TransformAxisSet") ? " (a TransformAxisSet is format < 10901: re-save the model "
                                                      "with OpenSim 4)"
                                                    : ""));
    }
    joint.transform = ReadTransformAxes(st);
    // OpenSim orders a custom joint's coordinates by first appearance in its axes.
    std::vector<std::string> names;
    for (const auto& axis : joint.transform) {
      for (const auto& c : axis.coordinates) {
        if (std::find(names.begin(), names.end(), c) == names.end()) names.push_back(c);
      }
    }
    const auto elements = CoordinateElements(j);
    for (xml_node c : elements) {
      if (std::find(names.begin(), names.end(), c.attribute("name").value()) == names.end()) {
        out_.warnings.push_back(xml_.Where(c) + ": coordinate '" + c.attribute("name").value() + "' of joint '" +
                                joint.name + "' drives none of its axes; ignored (as OpenSim does)");
      }
    }
    for (const auto& name : names) {
      const MotionType motion = CustomMotionType(joint.transform, name);
      auto it = std::find_if(elements.begin(), elements.end(),
                             [&](const xml_node& c) { return name == c.attribute("name").value(); });
      CoordinateSpec spec = it != elements.end() ? ReadCoordinate(*it, motion) : DefaultCoordinate(joint, 0, motion);
      spec.name = name;
      joint.coordinates.push_back(std::move(spec));
      AddCoordinate(joint, name, motion);
    }
  }

  // OpenSim's rule (CustomJoint::constructCoordinates): an axis whose function is linear
  // with slope ±1 in the coordinate makes it rotational (axes 1–3) or translational
  // (4–6), the last such axis winning; any other function makes it coupled unless a
  // pure axis decided already.
  static MotionType CustomMotionType(const std::vector<TransformAxisSpec>& axes, const std::string& name) {
    std::optional<MotionType> motion;
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const auto& a = axes[i];
      if (std::find(a.coordinates.begin(), a.coordinates.end(), name) == a.coordinates.end()) continue;
      const bool pure = !a.function || (a.function->kind() == FunctionKind::kLinear &&
                                        a.function->num_arguments() == 1 &&
                                        std::abs(a.function->coefficients()[0]) == 1.0);
      if (pure) {
        motion = i < 3 ? MotionType::kRotational : MotionType::kTranslational;
      } else if (!motion) {
        motion = MotionType::kCoupled;
      }
    }
    return motion.value_or(MotionType::kCoupled);
  }

  std::vector<TransformAxisSpec> ReadTransformAxes(const xml_node& st) const {
    static constexpr std::array<std::string_view, 6> kNames = {"rotation1",    "rotation2",    "rotation3",
                                                               "translation1", "translation2", "translation3"};
    std::vector<TransformAxisSpec> axes(6);
    for (int i = 0; i < 6; ++i) axes[i].axis = Vec3::Unit(i % 3);  // OpenSim's defaults
    std::vector<xml_node> elements;
    for (xml_node n : Objects(st)) {
      if (std::string_view(n.name()) == "TransformAxis") elements.push_back(n);
    }
    if (elements.size() > 6) xml_.Fail(elements[6], "a SpatialTransform has six TransformAxis, this one more");
    for (std::size_t k = 0; k < elements.size(); ++k) {
      const xml_node a = elements[k];
      const std::string_view name = a.attribute("name").value();
      auto slot = std::find(kNames.begin(), kNames.end(), name);
      const std::size_t i = slot != kNames.end() ? static_cast<std::size_t>(slot - kNames.begin()) : k;
      axes[i] = ReadTransformAxis(a);
    }
    return axes;
  }

  TransformAxisSpec ReadTransformAxis(const xml_node& a) const {
    TransformAxisSpec axis;
    if (auto v = xml_.Vector3Of(a, "axis")) {
      if (v->norm() == 0) xml_.Fail(a.child("axis"), "TransformAxis axis is zero; expected a direction");
      axis.axis = v->normalized();
    }
    axis.coordinates = internal::Words(a.child("coordinates"));
    if (xml_node f = internal::FunctionElement(a, {"coordinates", "axis"})) {
      axis.function = internal::ReadFunction(xml_, f);
      const auto n_args = static_cast<std::size_t>(axis.function->num_arguments());
      if (n_args != 0 && n_args != axis.coordinates.size()) {
        xml_.Fail(f, "TransformAxis '" + std::string(a.attribute("name").value()) + "' names " +
                         std::to_string(axis.coordinates.size()) + " coordinate(s) but its <" + f.name() + "> takes " +
                         std::to_string(n_args) + "; list its arguments in <coordinates> (or make it a Constant)");
      }
    } else if (axis.coordinates.size() > 1) {
      xml_.Fail(a, "TransformAxis names several coordinates but no function; expected a function of them");
    }
    return axis;
  }

  // Frames no joint or marker uses (those inside forces, say) must not stop the model
  // from loading: one that does not resolve is left out with a warning.
  void ResolveOffsetFrames() {
    for (const xml_node f : offset_frames_) {
      const std::string path = PathOf(f);
      try {
        const FrameRef ref = ResolveFrame(path, f);
        out_.frames.push_back({f.attribute("name").value(), path, ref.body, ref.X_body_frame, xml_.Line(f)});
      } catch (const InputError& e) {
        out_.warnings.push_back(std::string(e.what()) + " (frame " + path + " not listed)");
      }
    }
  }

  // --- Constraints and markers ----------------------------------------------------

  bool Enabled(const xml_node& n) const {
    return !xml_.BoolOf(n, "isDisabled").value_or(false) && xml_.BoolOf(n, "isEnforced").value_or(true);
  }

  void ReadConstraints() {
    for (xml_node c : Objects(model_node_.child("ConstraintSet"))) {
      const std::string tag = c.name();
      const std::string name = c.attribute("name").value();
      if (!Enabled(c)) {
        out_.warnings.push_back(xml_.Where(c) + ": " + tag + " '" + name +
                                "' is not enforced (isEnforced false / isDisabled true); ignored as OpenSim does");
        continue;
      }
      if (tag != "CoordinateCouplerConstraint") {
        xml_.Fail(c, "constraint type <" + tag + "> ('" + name +
                         "') is not supported by kinefit; it reads CoordinateCouplerConstraint only (disable the "
                         "constraint with <isEnforced>false</isEnforced> if the IK may ignore it)");
      }
      CouplerSpec coupler;
      coupler.name = name;
      coupler.at = At(c);
      coupler.dependent = XmlFile::Text(c.child("dependent_coordinate_name"));
      coupler.independent = internal::Words(c.child("independent_coordinate_names"));
      if (coupler.dependent.empty() || coupler.independent.empty()) {
        xml_.Fail(c, "CoordinateCouplerConstraint '" + name +
                         "' needs <dependent_coordinate_name> and <independent_coordinate_names>");
      }
      xml_node f = internal::FunctionElement(c.child("coupled_coordinates_function"), {});
      if (!f) xml_.Fail(c, "CoordinateCouplerConstraint '" + name + "' has no <coupled_coordinates_function>");
      coupler.function = internal::ReadFunction(xml_, f);
      if (const auto n = static_cast<std::size_t>(coupler.function.num_arguments());
          n != 0 && n != coupler.independent.size()) {
        xml_.Fail(f, "CoordinateCouplerConstraint '" + name + "' names " + std::to_string(coupler.independent.size()) +
                         " independent coordinate(s) but its <" + f.name() + "> takes " + std::to_string(n));
      }
      // The dependent coordinate is scale_factor · f(independent).
      if (const double scale = xml_.NumberOf(c, "scale_factor").value_or(1.0); scale != 1.0) {
        coupler.function = Function::Multiplier(scale, coupler.function);
      }
      out_.spec.couplers.push_back(std::move(coupler));
    }
  }

  void ReadMarkers() {
    for (xml_node m : Objects(model_node_.child("MarkerSet"))) {
      const std::string name = m.attribute("name").value();
      FrameRef frame;
      if (xml_node body = m.child("body")) {
        frame = ResolveName(PathOf(m), body);
      } else {
        xml_node socket = m.child("socket_parent_frame");
        if (!socket) socket = ConnecteeName(m, {"parent_frame"});
        if (!socket) xml_.Fail(m, "marker '" + name + "' names no frame; expected <socket_parent_frame>");
        frame = ResolveName(PathOf(m), socket);
      }
      if (frame.body == kGround) {
        out_.warnings.push_back(xml_.Where(m) + ": marker '" + name +
                                "' is fixed to ground; kinefit fits markers on bodies only, ignored");
        continue;
      }
      const Vec3 location = xml_.Vector3Of(m, "location").value_or(Vec3::Zero());
      out_.spec.sensors.push_back(
          {name, "position", frame.body, frame.X_body_frame * Pose{Mat3::Identity(), location}, At(m)});
      out_.marker_fixed.push_back(xml_.BoolOf(m, "fixed").value_or(false));
    }
  }

  // One line for the parts of the model that are not kinematics.
  void SummariseIgnored() {
    static const std::set<std::string_view> kRead = {"BodySet", "JointSet", "ConstraintSet", "MarkerSet",
                                                     "Ground",  "gravity",  "credits",       "publications",
                                                     "length_units", "force_units", "defaults"};
    std::vector<std::string> ignored;
    for (xml_node n : model_node_.children()) {
      if (!IsElement(n) || kRead.count(n.name())) continue;
      const auto objects = Objects(n);
      if (objects.empty()) continue;
      ignored.push_back(std::string(n.name()) + " (" + std::to_string(objects.size()) + ")");
    }
    if (!ignored.empty()) {
      out_.warnings.insert(out_.warnings.begin(),
                           xml_.file() + ": not kinematics, ignored: " + Join(ignored) +
                               " (muscles, forces, geometry, probes, controllers and contact play no part in IK)");
    }
  }

  const XmlFile& xml_;
  xml_node model_node_;
  OsimModel out_;
  std::map<std::string, FrameNode> frames_;
  std::vector<xml_node> bodies_;
  std::vector<xml_node> offset_frames_;
  std::string ground_name_ = kGround;
};

}  // namespace

OsimModel ParseOsim(std::string text, const std::string& name_for_errors) {
  const XmlFile xml(std::move(text), name_for_errors);
  return Reader(xml).Read();
}

OsimModel ReadOsim(const std::string& path) { return ParseOsim(ReadFile(path), path); }

Model LoadAnyModel(const std::string& model, const std::string& sensors, std::vector<std::string>* warnings) {
  if (std::filesystem::path(model).extension() != ".osim") return LoadModel(model, sensors);
  OsimModel om = ReadOsim(model);
  if (!sensors.empty()) om.spec.sensors = LoadSensorSet(sensors);
  if (warnings != nullptr) warnings->insert(warnings->end(), om.warnings.begin(), om.warnings.end());
  return BuildModel(om.spec);
}

}  // namespace kinefit::opensim
