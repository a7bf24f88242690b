#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "commands.h"
#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/ik/outputs.h"
#include "kinefit/ik/weights_file.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/report/report.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/imu_tool.h"

namespace kinefit::cli {

namespace {
double LockNumber(std::string_view token, const std::string& text, const std::string& what) {
  const auto v = ParseDouble(token);
  if (!v || !std::isfinite(*v)) throw InputError("--lock '" + text + "': " + what);
  return *v;
}
}  // namespace

// JOINT:AXES[:STIFFNESS|hard][@T0-T1], AXES e.g. 3 or 23 or 2,3: one lock per axis.
std::vector<LockSpec> ParseLockArg(const std::string& text) {
  const std::string form = "JOINT:AXES[:STIFFNESS|hard][@T0-T1], e.g. LKnee:23, LKnee:3:1e3, LAnkle:123:hard@2-4";
  std::string body = text, interval;
  if (const auto at = text.find('@'); at != std::string::npos) {
    body = text.substr(0, at);
    interval = text.substr(at + 1);
  }
  const auto parts = SplitEach(body, ':');
  if (parts.size() < 2 || parts.size() > 3 || parts[0].empty() || parts[1].empty()) {
    throw InputError("--lock '" + text + "': expected " + form);
  }
  LockSpec lock;
  lock.joint = std::string(parts[0]);
  if (parts.size() == 3) {
    if (parts[2] == "hard") {
      lock.mode = "hard";
    } else {
      lock.stiffness = LockNumber(parts[2], text, "stiffness must be a positive number or 'hard'");
      if (!(lock.stiffness > 0.0 && lock.stiffness <= 1e12)) {
        throw InputError("--lock '" + text + "': stiffness must be a positive number up to 1e12, or 'hard'");
      }
    }
  }
  if (!interval.empty()) {
    const auto dash = interval.find('-', 1);
    const std::string bad = "the interval must be T0-T1 in seconds";
    if (dash == std::string::npos) throw InputError("--lock '" + text + "': " + bad);
    lock.t_begin_s = LockNumber(interval.substr(0, dash), text, bad);
    lock.t_end_s = LockNumber(interval.substr(dash + 1), text, bad);
    if (!(lock.t_begin_s <= lock.t_end_s)) throw InputError("--lock '" + text + "': T0 must not be after T1");
  }
  std::vector<LockSpec> out;
  bool seen[4] = {false, false, false, false};
  for (char c : parts[1]) {
    if (c == ',') continue;
    if (c < '1' || c > '3') throw InputError("--lock '" + text + "': axes are digits 1, 2, 3");
    if (seen[c - '0']) throw InputError("--lock '" + text + "': axis " + std::string(1, c) + " is given twice");
    seen[c - '0'] = true;
    lock.axis = c - '0';
    out.push_back(lock);
  }
  if (out.empty()) throw InputError("--lock '" + text + "': expected " + form);
  return out;
}

std::vector<LockSpec> ExpandLocks(const std::vector<std::string>& args) {
  std::vector<LockSpec> out;
  for (const auto& a : args) {
    for (LockSpec& l : ParseLockArg(a)) out.push_back(std::move(l));
  }
  return out;
}

void RequireInputsKept(const OutputSet& set, const IkArgs& a) {
  set.RequireNotReplaced(a.data, "--data");
  set.RequireNotReplaced(a.model, "--model");
  set.RequireNotReplaced(a.sensors, "--sensors");
  set.RequireNotReplaced(a.map, "--map");
  set.RequireNotReplaced(a.weights, "--weights");
  set.RequireNotReplaced(a.reference, "--reference");
}

namespace {
// The reference motion (--reference, else truth.mot beside synth data), read and checked
// before the solve so that a wrong file fails at once.
std::optional<io::NumericTable> ReadReference(const IkArgs& a, const Model& model, std::filesystem::path* path) {
  std::filesystem::path& reference = *path;
  reference = a.reference;
  std::error_code ec;
  if (reference.empty() && std::filesystem::is_directory(a.data, ec) && std::filesystem::exists(std::filesystem::path(a.data) / "truth.mot")) {
    reference = std::filesystem::path(a.data) / "truth.mot";
  }
  if (reference.empty()) return std::nullopt;
  io::NumericTable table = io::ReadSto(reference);
  const std::vector<std::string> labels = CoordinateLabels(model);
  bool any = false;
  for (std::size_t k = 6; k < labels.size() && !any; ++k) any = table.Column(labels[k]) >= 0;
  if (!any && labels.size() > 6) {
    throw InputError::InFile(reference.string(), "no column is one of model '" + model.name() + "''s joint angles (" + labels[6] +
                                                     ", ...): --reference compares columns of the same name; "
                                                     "rename the columns or leave --reference out");
  }
  return table;
}
}  // namespace

IkRun TrackInto(const IkArgs& a, const OutputSet& set, const std::filesystem::path& dir, bool print) {
  Stage reading("reading the model and the measurements");
  Model model = opensim::LoadAnyModel(a.model, a.sensors);
  if (model.sensors().empty() && a.map.empty()) {
    throw InputError("model '" + model.name() + "' has no sensors: give --sensors (a built-in set such as v1-markers, or a file), or --map");
  }
  if (!a.locks.empty()) model = WithLocks(model, ExpandLocks(a.locks));
  std::vector<std::string> notes;
  std::string model_yaml;  // written beside the outputs when the map gave the model its sensors
  Measurements data = LoadMeasurements(a.data, &notes);
  if (!a.map.empty()) {  // lab labels → the model's sensors (docs/real-data.md)
    const SensorMap map = LoadSensorMap(a.map);
    data = ApplySensorMap(map, data, nullptr, &notes);
    if (model.sensors().empty()) {
      model = ModelWithMapSensors(model, map, data, &notes);
      model_yaml = ModelToYaml(model, "the model kinefit ik used: sensors from map " + map.source);
    }
  }
  CheckOutputNames(model);
  if (print) for (const auto& n : notes) fmt::print("note: {}\n", n);
  TrackingOptions o;
  if (a.solver == "penalty") o.solver = SolverKind::kPenalty;
  else if (a.solver != "lm") throw InputError("--solver must be lm or penalty, got '" + a.solver + "'");
  o.rate_hz = a.rate_hz;
  o.realtime = a.realtime;
  o.allow_underdetermined = a.allow_underdetermined;
  o.max_gap_fill_s = a.fill_gaps_s;
  if (a.dropout_policy == "hold") o.dropout_policy = DropoutPolicy::kHold;
  else if (a.dropout_policy != "remove") throw InputError("--dropout-policy must be remove or hold");
  if (!a.robust.empty()) o.lm.robust_loss = ParseRobustLoss(a.robust);
  if (!a.weights.empty()) ApplyWeightsFile(a.weights, model, o.lm);
  if (a.smooth_deg < 0.0 || !std::isfinite(a.smooth_deg)) throw InputError("--smooth must be a positive number of degrees per frame");
  if (a.smooth_deg > 0.0) {
    o.lm.prior_always = true;
    o.lm.prior_sigma = a.smooth_deg * M_PI / 180.0;
  }

  std::filesystem::path reference;
  const std::optional<io::NumericTable> reference_table = ReadReference(a, model, &reference);
  Stage solving("solving the frames");
  IkRun run{model, Track(model, data, o), {}, std::nullopt};
  run.info.run_id = set.run_id();
  run.info.model_name = model.name();
  // Data staged in the same set (demo) are named where they will be.
  const std::filesystem::path data_abs = std::filesystem::absolute(a.data), data_final = set.FinalPath(data_abs);
  run.info.data_path = data_final == data_abs ? a.data : data_final.string();
  run.info.duration_s = run.result.time_s.empty() ? 0.0 : run.result.time_s.back() - run.result.time_s.front();
  run.info.rate_hz = run.result.time_s.size() > 1 ? (run.result.time_s.size() - 1) / run.info.duration_s : 0.0;
  if (reference_table) run.truth = CompareAngles(model, run.result, *reference_table);
  const AngleErrors* truth = run.truth ? &*run.truth : nullptr;
  Stage writing("writing the outputs");
  WriteTrackingOutputs(dir, model, run.result, run.info, truth);
  if (!model_yaml.empty()) WriteFileAtomic(dir / "model.yaml", "# kinefit run " + set.run_id() + "\n" + model_yaml);
  if (print) fmt::print("{}", FormatTrackingSummary(model, run.result, run.info, truth));
  if (!a.no_report && run.result.frames.size() > kMaxReportFrames) {
    if (print) {
      fmt::print("report: not written: {} frames, more than the {} a report draws (a browser cannot open a larger page); the "
                 "other outputs are complete\n", run.result.frames.size(), kMaxReportFrames);
    }
  } else if (!a.no_report) {
    Stage report("writing the report");
    const ReportResult r = WriteRunReport(a, dir, model, data, reference);
    if (print) {
      for (const auto& n : r.notes) fmt::print("report: {}\n", n);
      fmt::print("report: {} ({:.0f} KiB)\n", set.FinalPath(r.path).string(), static_cast<double>(r.bytes) / 1024.0);
    }
  }
  NoteTrackingQuality(run.result);
  return run;
}

IkRun RunIk(const IkArgs& a, bool print) {
  OutputSet set(a.out, "ik");  // an unusable location fails here, before the solve
  RequireInputsKept(set, a);
  IkRun run = TrackInto(a, set, set.staging(), print);
  Stage commit("moving the outputs into place");
  set.Commit();
  if (print) fmt::print("wrote run {} to {}\n", set.run_id(), set.dir().string());
  return run;
}

namespace {

bool IsOpenSimRun(const IkArgs& a) { return !a.setup.empty() || std::filesystem::path(a.model).extension() == ".osim"; }

// `ik --setup` or `ik --model X.osim`: OpenSim's IK tool, OpenSim's outputs.
void RunOpenSimIk(const IkArgs& a) {
  if (!a.setup.empty() && opensim::SetupToolName(a.setup).starts_with("IMU")) return RunImuIk(a);  // OpenSense's
  opensim::IkToolOverrides o;
  if (a.model != IkArgs{}.model) o.model_file = a.model;
  o.marker_file = a.data;
  if (!a.time_range_s.empty()) {
    if (a.time_range_s.size() != 2 || !(a.time_range_s[0] <= a.time_range_s[1])) {
      throw InputError("--time-range takes two times in seconds, start ≤ end, e.g. --time-range 0.4 1.6");
    }
    o.time_range_s = std::array<double, 2>{a.time_range_s[0], a.time_range_s[1]};
  }
  const opensim::IkToolRun run = opensim::RunIkTool(a.setup, o, a.out);
  for (const auto& w : run.problem.warnings) fmt::print("note: {}\n", w);
  const auto& r = run.result;
  double us = 0, objective = 0;
  for (std::size_t f = 0; f < r.states.size(); ++f) {
    us += r.solve_us[f];
    objective += r.objective[f];
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, r.states.size()));
  fmt::print("{} frames, {} markers, {} coordinate tasks: mean objective {:.6g}, {:.1f} µs per frame, {} not converged\n",
             r.states.size(), run.problem.data.num_sensors(), run.problem.coordinate_targets.size(), objective / n, us / n,
             r.not_converged);
  fmt::print("wrote {} files to {}\n", run.written.size(), a.out);
}

}  // namespace

void AddTrackingOptions(CLI::App* c, IkArgs& a) {
  c->add_option("--solver", a.solver, "lm (default) or penalty (the thesis's method)")->capture_default_str();
  c->add_option("--rate", a.rate_hz, "Computation rate, Hz (resamples the measurements)")->check(Bounded(1e-3, kMaxRate_hz, "Hz"));
  c->add_option("--lock", a.locks, "JOINT:AXES[:STIFFNESS|hard][@T0-T1] (repeatable), e.g. LKnee:23");
  c->add_option("--weights", a.weights, "YAML file with per-sensor sigmas and robust-loss choices");
  c->add_option("--robust", a.robust, "Robust loss for every sensor: huber or cauchy");
  c->add_option("--dropout-policy", a.dropout_policy, "remove (default) or hold (the thesis's policy)")->capture_default_str();
  c->add_option("--smooth", a.smooth_deg,
                "Constant-velocity prior on every frame, sigma in degrees per frame (e.g. 0.5): smooths noise; default: "
                "only where a segment is under-determined")
      ->check(Bounded(0.0, 180.0, "degrees per frame"));
  c->add_option("--fill-gaps", a.fill_gaps_s, "Interpolate gaps up to this many seconds before solving (offline)")
      ->check(Bounded(0.0, 3600.0, "s"));
  c->add_option("--reference", a.reference, "Reference .mot to compare joint angles with (default: truth.mot beside the data)");
  c->add_flag("--realtime", a.realtime, "Bounded iterations and a time budget per frame");
  c->add_flag("--allow-underdetermined", a.allow_underdetermined, "Run even if some segment is not observable");
  c->add_flag("--no-report", a.no_report, "Do not write OUT/report.html");
}

void RegisterIkCommand(CLI::App& app) {
  static IkArgs a;
  auto* c = app.add_subcommand("ik", "Track measured motion: inverse kinematics for every frame");
  c->add_option("--model", a.model, "Built-in model or model file (e.g. a calibrated subject)")->capture_default_str();
  c->add_option("--sensors", a.sensors, "Sensor set (built-in or file); default: the model file's own sensors");
  c->add_option("--data", a.data, "Measurements: .c3d, .trc, OpenSense .sto, kinefit .tsv, or a 'kinefit synth' directory");
  c->add_option("--setup", a.setup, "OpenSim IK setup (Setup_IK.xml): run it as OpenSim's IK tool does; --model, --data, --time-range override its fields");
  c->add_option("--time-range", a.time_range_s, "T0 T1: the frames to solve, seconds (OpenSim runs)")->expected(2);
  c->add_option("--map", a.map, "Sensor map (built-in or file): data labels → the model's sensors (and their placement when the model has none)");
  c->add_option("-o,--out", a.out, "Output directory")->required();
  AddTrackingOptions(c, a);
  c->callback([] {
    if (IsOpenSimRun(a)) return RunOpenSimIk(a);
    if (a.data.empty()) throw InputError("ik: give --data (measurements), or --setup (an OpenSim IK setup)");
    RunIk(a, true);
  });
}

}  // namespace kinefit::cli
