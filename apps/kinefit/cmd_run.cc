// `kinefit run`: calibration and tracking in one run (the thesis needed two programs).
//
//   kinefit run --model lower-limb --sensors v3-clusters --calibration hips knees ankles
//               --data trial1 [trial2 ...] -o DIR
//
// Writes DIR/subject.yaml and DIR/calibration.json, then tracks every trial with that
// model: into DIR itself for one trial, into DIR/<trial name>/ for several (each with a
// copy of calibration.json, so its report shows the calibration table).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <set>

#include "calibrate_command.h"
#include "commands.h"
#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"

namespace kinefit::cli {

namespace {

namespace fs = std::filesystem;

// The name of a trial's output directory: its file or directory name without extension.
std::string TrialName(const std::string& path) {
  return fs::path(LastName(path)).stem().string();  // "trial/" → "trial"
}

}  // namespace

void RunCalibrateAndTrackInto(RunArgs& a, OutputSet& set, const fs::path& out) {
  std::vector<fs::path> trial_dirs;
  std::set<std::string> seen;
  for (const std::string& t : a.trials) {
    const std::string name = TrialName(t);
    if (a.trials.size() > 1 && !seen.insert(name).second) {
      throw InputError("kinefit run: two trials are named '" + name + "'; their outputs would overwrite each other (rename one)");
    }
    trial_dirs.push_back(a.trials.size() > 1 ? out / name : a.trial_subdir.empty() ? out : out / a.trial_subdir);
  }
  CalibrateArgs& c = a.calibrate;
  for (const std::string& d : c.data) set.RequireNotReplaced(d, "--calibration");
  for (const std::string& t : a.trials) set.RequireNotReplaced(t, "--data");
  c.out = (out / "subject.yaml").string();
  c.json = (out / "calibration.json").string();
  c.out_shown = set.FinalPath(c.out).string();
  c.json_shown = set.FinalPath(c.json).string();
  fmt::print("== calibration from {} exercise(s)\n", c.data.size());
  {
    Stage calibrating("calibrating");
    RunCalibrate(c, true);
  }

  const std::string calibration_json = ReadFile(c.json);
  for (std::size_t k = 0; k < a.trials.size(); ++k) {
    IkArgs ik = a.ik;
    ik.model = c.out;
    ik.sensors.clear();  // the calibrated model carries its sensors, placed on the subject
    ik.map = c.map;
    ik.data = a.trials[k];
    ik.out = set.FinalPath(trial_dirs[k]).string();
    if (trial_dirs[k] != out) WriteFileAtomic(trial_dirs[k] / "calibration.json", calibration_json);
    fmt::print("\n== tracking {} with the calibrated model\n", a.trials[k]);
    TrackInto(ik, set, trial_dirs[k], true);
    if (Interrupted()) break;  // the interrupted trial is written; the others are not started
  }
}

void RunCalibrateAndTrack(RunArgs& a) {
  OutputSet set(a.out, "run");  // an unusable location fails here, before the work
  RunCalibrateAndTrackInto(a, set, set.staging());
  Stage commit("moving the outputs into place");
  set.Commit();
  fmt::print("wrote run {} to {}\n", set.run_id(), set.dir().string());
}

void RegisterRunCommand(CLI::App& app) {
  const auto args = std::make_shared<RunArgs>();
  RunArgs& a = *args;
  auto* c = app.add_subcommand("run", "Calibrate from exercises, then track trials with the calibrated model, in one run");
  c->add_option("--model", a.calibrate.model, "Generic model: built-in or model file")->capture_default_str();
  c->add_option("--sensors", a.calibrate.sensors, "Sensor set the data were recorded with (built-in or file)");
  c->add_option("--map", a.calibrate.map, "Sensor map for lab files: data labels → the model's sensors");
  c->add_option("--calibration", a.calibrate.data, "Calibration exercises (files or 'kinefit synth' directories)")
      ->required()
      ->expected(1, -1);
  c->add_option("--data", a.trials, "Trials to track with the calibrated model")->required()->expected(1, -1);
  c->add_option("-o,--out", a.out, "Output directory: subject.yaml, calibration.json and the tracking outputs")->required();
  c->add_option("--name", a.calibrate.name, "Name of the calibrated model (default: the generic model's)");
  AddCalibrationOptions(c, a.calibrate);
  AddTrackingOptions(c, a.ik);
  c->callback([args] { RunCalibrateAndTrack(*args); });
}

}  // namespace kinefit::cli
