#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <filesystem>

#include "commands.h"
#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/results/tracking_setup.h"
#include "kinefit/math/units.h"
#include "kinefit/results/outputs.h"
#include "kinefit/results/sinks.h"
#include "kinefit/ik/trial_stream.h"
#include "kinefit/io/trc_reader.h"
#include "kinefit/motion/measurement_blocks.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/report/report.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/imu_tool.h"

namespace kinefit::cli {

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
  const std::vector<std::string> labels = AngleColumnsFor(model, AngleConvention::kClinical).labels;
  if (!ReferenceConvention(model, table) && labels.size() > 6) {
    throw InputError::InFile(reference.string(), "no column is one of model '" + model.name() + "''s joint angles (" + labels[6] +
                                                     ", ...): --reference compares columns of the same name; "
                                                     "rename the columns or leave --reference out");
  }
  return table;
}
}  // namespace

namespace {
// A trial `ik` may track as it reads it (docs/scale.md, "Streaming"): a TRC or C3D without
// the options that need the whole trial at once (--rate resamples, --lowpass filters
// forwards and backwards). ReadInBlocks decides for --map.
bool Streamable(const IkArgs& a) {
  const std::filesystem::path p(a.data);
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::error_code ec;
  return (ext == ".trc" || ext == ".c3d") && std::filesystem::is_regular_file(p, ec) && a.rate_hz == 0.0 && a.lowpass_hz == 0.0;
}

// The trial as `ik` tracks it: read whole (`data`) or in blocks (`blocks`, scanned).
struct IkTrial {
  TrackingInputs in;
  TrackingOptions options;
  std::vector<std::string> notes;
  std::unique_ptr<FrameBlocks> blocks;
  std::optional<ScannedTrial> scan;
};

IkTrial ReadWhole(const IkArgs& a, Model loaded) {
  std::vector<std::string> notes;
  Measurements raw = LoadMeasurements(a.data, &notes);
  IkTrial t;
  t.in = PrepareTrackingInputs(std::move(loaded), std::move(raw), a.map, a.locks);
  t.notes = std::move(notes);
  t.notes.insert(t.notes.end(), t.in.notes.begin(), t.in.notes.end());
  Measurements& data = t.in.data;
  CheckOutputNames(t.in.model);
  if (!a.time_range_s.empty()) data = CropToTimeRange(data, a.time_range_s.at(0), a.time_range_s.at(1));
  if (a.lowpass_hz > 0.0) t.notes.push_back(LowpassMarkers(data, a.lowpass_hz));
  t.options = MakeTrackingOptions(a, t.in.model);
  return t;
}

// Reads the file twice before tracking (ScanTrial), through the map and the time range as
// ReadWhole does; nullopt when the map needs the whole trial (MapAppliesPerBlock) or only
// ReadTrc can read the file.
std::optional<IkTrial> ReadInBlocks(const IkArgs& a, const Model& loaded) {
  IkTrial t;
  t.blocks = OpenLabFileBlocks(a.data);
  Measurements sensors = t.blocks->sensors();
  if (!a.map.empty()) {
    SensorMap map = LoadSensorMap(a.map);
    if (!MapAppliesPerBlock(map, loaded)) return std::nullopt;
    t.blocks = MapBlocks(std::move(t.blocks), std::move(map));
  }
  t.in = PrepareTrackingInputs(loaded, std::move(sensors), a.map, a.locks);
  CheckOutputNames(t.in.model);
  if (!a.time_range_s.empty()) t.blocks = CropBlocks(std::move(t.blocks), a.time_range_s.at(0), a.time_range_s.at(1));
  t.options = MakeTrackingOptions(a, t.in.model);
  try {
    t.scan = ScanTrial(t.in.model, *t.blocks, t.options);
  } catch (const io::TrcNeedsWholeFile&) {
    return std::nullopt;
  }
  t.notes = t.blocks->Warnings();
  t.notes.insert(t.notes.end(), t.in.notes.begin(), t.in.notes.end());
  return t;
}
}  // namespace

IkRun TrackInto(const IkArgs& a, OutputSet& set, const std::filesystem::path& dir, bool print) {
  Stage reading("reading the model and the measurements");
  Model loaded = opensim::LoadAnyModel(a.model, a.sensors);
  std::optional<IkTrial> trial;
  if (Streamable(a)) trial = ReadInBlocks(a, loaded);
  if (!trial) trial = ReadWhole(a, std::move(loaded));
  const Model& model = trial->in.model;
  // written beside the outputs when the map gave the model its sensors
  const std::string model_yaml = trial->in.sensors_from_map ? ModelToYaml(model, "the model kinefit ik used: sensors from map " + trial->in.map_source) : "";
  if (print) for (const auto& n : trial->notes) fmt::print("note: {}\n", n);
  const TrackingOptions& o = trial->options;

  std::filesystem::path reference;
  const std::optional<io::NumericTable> reference_table = ReadReference(a, model, &reference);
  RunInfo info;
  info.run_id = set.run_id();
  info.model_name = model.name();
  info.provenance = TrackingProvenance(a, model);
  // Data staged in the same set (demo) are named where they will be.
  const std::filesystem::path data_abs = std::filesystem::absolute(a.data), data_final = set.FinalPath(data_abs);
  info.data_path = data_final == data_abs ? a.data : data_final.string();
  info.angles = ParseAnglesOption(a.angles);
  info.fill = *ParseFillPolicy(a.fill);  // checked by the option
  if (info.fill == FillPolicy::kNaN) for (const char* name : kNaNRowFiles) set.AllowNaNRows(dir / name);
  Stage solving("solving the frames and writing the outputs");
  StreamedRun streamed = [&] {
    const StopOnSignals stop;  // SIGINT, SIGTERM: stop at the frame, write the frames so far
    const TrackingProgress progress = FrameProgress(print);
    const io::NumericTable* ref = reference_table ? &*reference_table : nullptr;
    if (trial->scan) return TrackToFiles(dir, model, *trial->blocks, *trial->scan, o, info, ref, stop.flag(), &progress);
    return TrackToFiles(dir, model, trial->in.data, o, info, ref, stop.flag(), &progress);
  }();
  IkRun run{model, std::move(streamed.summary), std::move(streamed.info), std::move(streamed.truth)};
  const AngleErrors* truth = run.truth ? &*run.truth : nullptr;
  if (!model_yaml.empty()) WriteFileAtomic(dir / "model.yaml", "# kinefit run " + set.run_id() + "\n" + model_yaml);
  if (print) fmt::print("{}", FormatTrackingSummary(model, run.result, run.info, truth));
  const std::size_t frames = run.result.stats.frames;
  if (!a.no_report && frames > kMaxReportFrames) {
    if (print) {
      fmt::print("report: not written: {} frames, more than the {} (1 hour at 100 Hz) a report draws; the other outputs are "
                 "complete: `kinefit report DIR --time-range T0 T1` draws a part\n", frames, kMaxReportFrames);
    }
  } else if (!a.no_report && !run.result.interrupted) {
    Stage report("writing the report");
    // A streamed run holds no measurements: the report reads what it needs itself.
    const ReportResult r = WriteRunReport(a, dir, model, trial->scan ? nullptr : &trial->in.data, reference);
    if (print) {
      for (const auto& n : r.notes) fmt::print("report: {}\n", n);
      fmt::print("report: {} ({:.0f} KiB)\n", set.FinalPath(r.path).string(), static_cast<double>(r.bytes) / 1024.0);
    }
  }
  if (!print && a.quiet) for (const auto& w : run.result.warnings) fmt::print(stderr, "warning: {}\n", w);
  NoteTrackingQuality(run.result, a.strict);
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

// OpenSim's motion file goes into the run folder beside kinefit's own files: a setup whose
// <output_motion_file> takes one of their names would have one silently replace the other,
// so it is refused before any work (without a setup the name is <trial>_ik.mot).
void RequireDistinctMotionFile(const std::string& setup_file) {
  if (setup_file.empty()) return;
  const opensim::IkSetup s = opensim::ReadIkSetup(setup_file);
  const std::string name = s.output_motion_file.filename().string();
  for (const char* own : {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv", "frames.csv",
                          "summary.json", "model.yaml", "report.html", kManifestName}) {
    if (name != own) continue;
    const auto line = s.lines.find("output_motion_file");
    throw InputError(setup_file + ":" + (line != s.lines.end() ? std::to_string(line->second) : "?") +
                     ": <output_motion_file> '" + name +
                     "' is the name of one of kinefit's own outputs in the same folder: give the motion file another "
                     "name in the setup (OpenSim's convention: <trial>_ik.mot)");
  }
}

bool IsOpenSimRun(const IkArgs& a) { return !a.setup.empty() || std::filesystem::path(a.model).extension() == ".osim"; }

// `ik --setup` or `ik --model X.osim`: OpenSim's IK tool and OpenSim's files, plus kinefit's
// outputs (segment poses, errors, summary.json, model.yaml) and report beside them, as one
// output set.
void RunOpenSimIk(const IkArgs& a) {
  if (!a.setup.empty() && opensim::SetupToolName(a.setup).starts_with("IMU")) return RunImuIk(a);  // OpenSense's
  opensim::ToolOverrides o;
  if (a.model != IkArgs{}.model) o.model_file = a.model;
  o.data_file = a.data;
  if (!a.time_range_s.empty()) {
    if (a.time_range_s.size() != 2 || !(a.time_range_s[0] <= a.time_range_s[1])) {
      throw InputError("--time-range takes two times in seconds, start ≤ end, e.g. --time-range 0.4 1.6");
    }
    o.time_range_s = std::array<double, 2>{a.time_range_s[0], a.time_range_s[1]};
  }
  RequireDistinctMotionFile(a.setup);
  OutputSet set(a.out, "ik");
  const std::filesystem::path& dir = set.staging();
  const opensim::IkToolRun run = opensim::RunIkTool(a.setup, o, dir);
  for (const auto& w : run.problem.warnings) fmt::print("note: {}\n", w);
  const Model& model = run.problem.model;
  const TrackingResult tracked = opensim::ToTrackingResult(run.problem, run.result);
  RunInfo info;
  info.run_id = set.run_id();
  info.model_name = model.name();
  info.data_path = run.problem.marker_file;
  info.duration_s = tracked.time_s.size() > 1 ? tracked.time_s.back() - tracked.time_s.front() : 0.0;
  info.rate_hz = info.duration_s > 0.0 ? static_cast<double>(tracked.time_s.size() - 1) / info.duration_s : 0.0;
  info.sections["opensim"] = opensim::IkToolSummary(run.problem, run.result);
  info.provenance = TrackingProvenance(a, model);
  for (const std::string& named : {run.problem.marker_file, run.problem.osim.file}) {  // the files the setup names
    std::error_code ec;
    if (!named.empty() && std::filesystem::is_regular_file(named, ec)) info.provenance["inputs"][named] = HashFile(named);
  }
  Stage writing("writing the outputs");
  WriteTrackingOutputs(dir, model, tracked, info, nullptr);
  WriteFileAtomic(dir / "model.yaml", "# kinefit run " + set.run_id() + ": the model built from " + run.problem.osim.file +
                                          "\n" + ModelToYaml(model, "the markers and coordinate tasks of the IK run"));
  const nlohmann::json& s = info.sections["opensim"];
  fmt::print("{} frames, {} markers, {} coordinate tasks: mean objective {:.10g} m², {:.2f} iterations and {:.1f} µs per "
             "frame, {} not converged\n",
             tracked.time_s.size(), run.problem.data.num_sensors(), run.problem.coordinate_targets.size(),
             s["objective_mean_m2"].get<double>(), s["iterations_mean"].get<double>(), s["solve_us_mean"].get<double>(),
             run.result.not_converged);
  if (!a.no_report && tracked.frames.size() <= kMaxReportFrames) {
    Stage report("writing the report");
    ReportInput in;
    in.dir = dir;
    in.model = model;
    in.data = run.problem.marker_file;
    in.measurements = &run.problem.data;
    const ReportResult r = WriteReport(in);
    for (const auto& n : r.notes) fmt::print("report: {}\n", n);
    fmt::print("report: {} ({:.0f} KiB)\n", set.FinalPath(r.path).string(), static_cast<double>(r.bytes) / 1024.0);
  }
  Stage commit("moving the outputs into place");
  set.Commit();
  fmt::print("wrote run {} to {}\n", set.run_id(), set.dir().string());
}

}  // namespace

void AddTrackingOptions(CLI::App* c, IkArgs& a) {
  c->add_option("--solver", a.solver, "lm (default: least squares, joints exact) or penalty (joints and sensors as stiff springs; docs/penalty-solver.md)")->capture_default_str();
  c->add_option("--rate", a.rate_hz, "Computation rate, Hz (resamples the measurements)")->check(Bounded(1e-3, kMaxRate_hz, "Hz"));
  c->add_option("--lock", a.locks, "JOINT:AXES[:STIFFNESS|hard][@T0-T1] (repeatable), e.g. LKnee:23");
  c->add_option("--weights", a.weights, "YAML file with per-sensor sigmas and robust-loss choices");
  c->add_option("--robust", a.robust, "Robust loss for every sensor: huber or cauchy");
  c->add_option("--dropout-policy", a.dropout_policy, "A marker without a sample: remove (default: left out of that frame's fit) or hold (its last position kept at a tenth of "
                "the weight)")->capture_default_str();
  c->add_option("--smooth", a.smooth_deg,
                "Constant-velocity prior on every frame, sigma in degrees per frame (e.g. 0.5): smooths noise; default: "
                "only where a segment is under-determined")
      ->check(Bounded(0.0, 180.0, "degrees per frame"));
  c->add_option("--fill-gaps", a.fill_gaps_s, "Interpolate gaps up to this many seconds before solving (offline)")
      ->check(Bounded(0.0, 3600.0, "s"));
  c->add_option("--reference", a.reference, "Reference .mot to compare joint angles with (default: truth.mot beside the data)");
  AddAnglesOption(c, a.angles);
  c->add_flag("--realtime", a.realtime, "Bounded iterations and a time budget per frame");
  c->add_flag("--allow-underdetermined", a.allow_underdetermined, "Run even if some segment is not observable");
  c->add_flag("--no-report", a.no_report, "Do not write OUT/report.html");
  c->add_option("--lowpass", a.lowpass_hz,
                "Low-pass the marker trajectories first: zero-lag 4th-order Butterworth with this cutoff, Hz (6 is usual "
                "for walking); gaps split a trajectory")
      ->check(Bounded(0.01, 1e4, "Hz"));
  c->add_option("--fill", a.fill,
                "Rows of frames flagged failed or under-determined (a segment without sensors) in frames.csv: hold "
                "(default: the last good posture, the prior for a segment without sensors) or nan (NaN in the angle and "
                "pose files)")
      ->check(CLI::IsMember({"hold", "nan"}))
      ->capture_default_str();
  c->add_flag("--strict", a.strict, "Treat every warning as a failure: exit status 4 when any warning is given");
}

void RegisterIkCommand(CLI::App& app) {
  static IkArgs a;
  auto* c = app.add_subcommand("ik", "Track measured motion: inverse kinematics for every frame");
  c->footer(BuiltinsText());
  c->add_option("--model", a.model, "Built-in model or model file (e.g. a calibrated subject)")->capture_default_str();
  c->add_option("--sensors", a.sensors, "Sensor set (built-in or file); default: the model file's own sensors");
  c->add_option("--data", a.data, "Measurements: .c3d, .trc, OpenSense .sto, kinefit .tsv, or a 'kinefit synth' directory");
  c->add_option("--setup", a.setup, "OpenSim IK setup (Setup_IK.xml): run it as OpenSim's IK tool does; --model, --data, --time-range override its fields");
  c->add_option("--time-range", a.time_range_s, "T0 T1: only the frames from T0 to T1, seconds")->expected(2);
  c->add_option("--map", a.map, "Sensor map (built-in or file): data labels → the model's sensors (and their placement when the model has none)");
  c->add_option("-o,--out", a.out, "Output directory")->required();
  AddTrackingOptions(c, a);
  CLI::Option* quiet = c->add_flag("-q,--quiet", a.quiet, "Print only warnings (on stderr) and errors");
  c->add_flag("-v,--verbose", a.verbose, "Also print each stage as it starts and the progress of the frames (on stderr)")
      ->excludes(quiet);
  c->callback([] {
    SetVerbose(a.verbose);
    if (IsOpenSimRun(a)) return RunOpenSimIk(a);
    if (a.data.empty()) throw InputError("ik: give --data (measurements), or --setup (an OpenSim IK setup)");
    RunIk(a, !a.quiet);
  });
}

}  // namespace kinefit::cli
