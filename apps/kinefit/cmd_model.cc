#include <fmt/format.h>

#include <cmath>

#include "commands.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/model/model_file.h"
#include "kinefit/math/units.h"
#include "kinefit/motion/sensor_map.h"
#include "kinefit/synth/motion.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::cli {

namespace {

// Name, unit, default, range and flags: rotations in degrees, translations in metres.
void PrintCoordinates(const Model& m) {
  fmt::print("\ncoordinates:\n");
  for (const Coordinate& c : m.coordinates()) {
    const bool rad = c.unit == CoordinateUnit::kRadian;
    const double k = rad ? kDegPerRad : 1.0;
    std::string flags = c.locked ? " locked" : "";
    if (c.clamped) flags += " clamped";
    if (c.coupler >= 0) flags += " coupled";
    if (c.derived) flags += " (ball angle)";
    fmt::print("  {:<22} {:<3} of {:<10} default {:>9.4f}  range [{:.4g}, {:.4g}]{}\n", c.name, rad ? "deg" : "m",
               m.joint(c.joint).name, k * c.default_value, k * c.range_min, k * c.range_max, flags);
  }
}

}  // namespace

std::string BuiltinsText() {
  return fmt::format("built-in models: {}\nbuilt-in sensor sets: {}\nbuilt-in sensor maps: {}\nbuilt-in motions (synth): {}\n",
                     Join(BuiltinModels()), Join(BuiltinSensorSets()), Join(BuiltinSensorMaps()), Join(BuiltinMotions()));
}

void RegisterModelCommand(CLI::App& app) {
  auto* model = app.add_subcommand("model", "Inspect models; list the built-in models, sensor sets and maps");
  model->require_subcommand(1);
  model->add_subcommand("list", "List the built-in models, sensor sets, sensor maps and motions")->callback([] {
    fmt::print("{}(any of them, or a file, for --model, --sensors, --map, --motion; `kinefit model show NAME` prints one)\n",
               BuiltinsText());
  });
  auto* show = model->add_subcommand("show", "Print a model's segments, joints, sensors, DOF and observability");
  static std::string name = "lower-limb", sensors, yaml_out;
  show->add_option("model", name, "Built-in model name or model file")->capture_default_str();
  show->add_option("--sensors", sensors, "Built-in sensor set (v1-markers, v2-combined, ...) or sensor-set file");
  show->add_flag_callback("--yaml", [] { yaml_out = "yes"; }, "Print the model as a model file instead");
  show->callback([] {
    std::vector<std::string> notes;
    const Model m = opensim::LoadAnyModel(name, sensors, &notes);
    for (const auto& n : notes) fmt::print("note: {}\n", n);
    if (!yaml_out.empty()) {
      fmt::print("{}", ModelToYaml(m));
      return;
    }
    int n_ball = 0;
    for (const Joint& j : m.joints()) n_ball += j.type == JointType::kBall;
    fmt::print("model {}: {} segments, {} joints ({} ball), {} DOF, {} sensors, {} locks\n\n", m.name(),
               m.segments().size(), m.joints().size(), n_ball, m.num_dof(), m.sensors().size(), m.locks().size());
    const ObservabilityReport obs = CheckObservability(m);
    fmt::print("{:<12} {:<12} {:<8} {:>9} {:>8}  {}\n", "segment", "parent", "joint", "length_m", "sensors", "observable");
    for (std::size_t s = 0; s < m.segments().size(); ++s) {
      const Segment& seg = m.segments()[s];
      const bool root = seg.parent_joint < 0;
      fmt::print("{:<12} {:<12} {:<8} {:>9.4f} {:>8}  {}\n", seg.name,
                 root ? "(world)" : m.segments()[m.joints()[seg.parent_joint].parent].name,
                 root ? std::string(ToString(m.root_joint().type)) : std::string(ToString(m.joints()[seg.parent_joint].type)), seg.length_m,
                 m.SensorsOn(static_cast<int>(s)).size(), obs.segment_observable[s] ? "yes" : "NO");
    }
    fmt::print("\njoints:\n");
    for (const Joint& j : m.joints()) {
      const Vec3& p = j.X_parent_jointP.p;
      fmt::print("  {:<12} {:<6} {} -> {}  at [{:.4f}, {:.4f}, {:.4f}] in {}\n", j.name, ToString(j.type),
                 m.segments()[j.parent].name, m.segments()[j.child].name, p.x(), p.y(), p.z(), m.segments()[j.parent].name);
    }
    PrintCoordinates(m);
    if (!m.sensors().empty()) {
      fmt::print("\nsensors:\n");
      for (const Sensor& s : m.sensors()) {
        const Vec3& p = s.X_segment_sensor.p;
        fmt::print("  {:<11} {:<11} on {:<10} at [{:.4f}, {:.4f}, {:.4f}]\n", s.name, ToString(s.kind),
                   m.segments()[s.segment].name, p.x(), p.y(), p.z());
      }
    }
    for (const JointLock& l : m.locks()) {
      fmt::print("lock: {} axis {} ({}, stiffness {:g})\n", m.joints()[l.joint].name, l.axis + 1,
                 l.mode == LockMode::kHard ? "hard" : "soft", l.stiffness);
    }
    if (m.sensors().empty()) {
      fmt::print("\nobservability: no sensors (give --sensors SET to check a sensor set)\n");
    } else if (obs.AllObservable()) {
      fmt::print("\nobservability: every segment is observable (rank {} of {} DOF)\n", obs.rank, obs.num_dof);
    } else {
      fmt::print("\nobservability: {} DOF not observed (rank {} of {}):\n", obs.num_dof - obs.rank, obs.rank, obs.num_dof);
      for (const auto& u : obs.unobserved) fmt::print("  {}\n", u.message);
    }
  });
}

}  // namespace kinefit::cli
