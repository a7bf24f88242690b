// Each subcommand lives in its own cmd_<name>.cc and registers itself on the app.
// The CLI only parses arguments into options and calls one library function.
#pragma once

#include <signal.h>

#include <csignal>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calibrate_command.h"
#include "kinefit/common/output_set.h"
#include "kinefit/results/tracking_setup.h"
#include "kinefit/results/outputs.h"
#include "kinefit/results/sinks.h"
#include "kinefit/report/report.h"
#include "kinefit/model/model_spec.h"

namespace kinefit::cli {

void RegisterModelCommand(CLI::App& app);
void RegisterSynthCommand(CLI::App& app);
void RegisterDemoCommand(CLI::App& app);
void RegisterIkCommand(CLI::App& app);
void RegisterReportCommand(CLI::App& app);
void RegisterConvertCommand(CLI::App& app);
void RegisterCalibrateCommand(CLI::App& app);
void RegisterRunCommand(CLI::App& app);
void RegisterC3dCommand(CLI::App& app);
void RegisterImuPlaceCommand(CLI::App& app);
void RegisterBatchCommand(CLI::App& app);

// `kinefit ik`, callable from other commands (demo, run).
// The tracking settings (solver, locks, weights, ...) are the library's (results/tracking_setup.h).
struct IkArgs : TrackingSettings {
  std::string model = "lower-limb", sensors, data, out, reference;
  std::string map;  // sensor map for lab files (motion/sensor_map.h)
  std::string angles = "clinical";  // --angles: columns of joint_angles.mot (kinematics/clinical_angles.h)
  bool no_report = false;  // skip OUT/report.html
  bool strict = false;     // any warning makes the exit status 4
  // OpenSim's IK tool (opensim/ik_tool.h): a Setup_IK.xml, or an .osim --model.
  std::string setup;
  std::vector<double> time_range_s;  // --time-range T0 T1
  double lowpass_hz = 0.0;           // > 0: zero-lag Butterworth on marker trajectories first (motion/filter.h)
  bool quiet = false;                // only warnings and errors
  bool verbose = false;              // every stage and the progress printed on stderr
  std::string fill = "hold";         // --fill: rows of failed/under-determined frames (results/outputs.h FillPolicy)
};
struct IkRun {
  Model model;
  TrackingSummary result;  // the frames went to the output files as they came (results/sinks.h)
  RunInfo info;
  std::optional<AngleErrors> truth;
};
// `ik --setup` with an OpenSense setup: an IMUInverseKinematicsTool runs OpenSense's IMU
// IK; an IMUPlacer is refused, naming imu-place (cmd_imu.cc).
void RunImuIk(const IkArgs& args);
// Tracks into its own output set at args.out (common/output_set.h).
IkRun RunIk(const IkArgs& args, bool print);
// Tracks into `dir`, a directory of `set` (several trials share one set in `run`).
IkRun TrackInto(const IkArgs& args, OutputSet& set, const std::filesystem::path& dir, bool print);
// Refuses inputs of `args` that `set` would replace.
void RequireInputsKept(const OutputSet& set, const IkArgs& args);
// The options of `ik` that tune tracking (solver, locks, weights, dropouts, report), for
// the commands that track after something else (run).
void AddTrackingOptions(CLI::App* command, IkArgs& a);
// `kinefit run`: calibrate from a.calibrate.data into out/subject.yaml and
// out/calibration.json, then track every trial with that model (cmd_run.cc). One trial is
// tracked into out/`trial_subdir` when set, else into out; several into out/<trial name>/.
// All of it is one output set.
struct RunArgs {
  CalibrateArgs calibrate;
  IkArgs ik;
  std::vector<std::string> trials;
  std::string out, trial_subdir;
};
void RunCalibrateAndTrack(RunArgs& a);
// The same into `dir`, a directory of `set` (demo writes its data beside).
void RunCalibrateAndTrackInto(RunArgs& a, OutputSet& set, const std::filesystem::path& dir);
// Writes dir/report.html for a run whose outputs were just written there (cmd_report.cc).
// `data`: the measurements as the run saw them; nullptr (a streamed run) lets the report
// read what it needs from a.data.
ReportResult WriteRunReport(const IkArgs& a, const std::filesystem::path& dir, const Model& model, const Measurements* data,
                            const std::filesystem::path& reference);

// Exit codes (the table in the README and docs/reliability.md).
constexpr int kExitInput = 1;         // bad input or configuration; nothing written
constexpr int kExitUsage = 2;         // bad command line
constexpr int kExitInternal = 3;      // a bug; nothing written
constexpr int kExitPoorFrames = 4;    // outputs written, but some frames failed or fit poorly (flagged)
constexpr int kExitResource = 5;      // out of memory, disk full, file-size limit, output directory in use

// The exit status of a run that did not throw: kExitPoorFrames once any tracked trial had
// failed or poorly fitting frames or a warning that doubts the whole result (units, up
// axis, solve quality), or with `strict` any warning at all; else 0.
int ExitStatus();
void NoteTrackingQuality(const TrackingSummary& result, bool strict);

// While alive, SIGINT and SIGTERM set flag() (to the signal's number) instead of ending the
// process: the tracking loop stops at the frame and the run writes its partial result.
// The destructor restores the previous handlers; after a signal the exit status is
// 128 + its number (130, 143) and Interrupted() is true.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
  const volatile std::sig_atomic_t* flag() const;

 private:
  struct sigaction previous_int_{}, previous_term_{};
};
bool Interrupted();
// Outputs were written, but some are flagged or failed (batch): exit status kExitPoorFrames.
void NoteFlaggedOutputs();

// "built-in models: lower-limb, ...", one line each for models, sensor sets, maps, motions.
std::string BuiltinsText();

// The command line as given (main sets it), quoted where a word needs it: provenance.
void SetCommandLine(int argc, char** argv);
const std::string& CommandLine();
// summary.json's "provenance" of a tracking run (ik/outputs.h RunInfo).
nlohmann::json TrackingProvenance(const IkArgs& args, const Model& model);

// What the run is doing, for the message when it runs out of memory ("solving the
// frames"); a Stage sets it for its scope.
const char* CurrentStage();
// --verbose: every Stage is printed (on stderr, with the seconds since the start) as it begins.
void SetVerbose(bool verbose);
// The progress of a long tracking run (results/sinks.h), on stderr: on a terminal one line
// rewritten in place; with --verbose a line per tenth of the trial, also when piped; none
// when `print` is false (--quiet) or stderr is not a terminal.
TrackingProgress FrameProgress(bool print);
class Stage {
 public:
  explicit Stage(const char* what);
  ~Stage();
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;
 private:
  const char* previous_;
  int exceptions_;
};

// An option's value must be a finite number in [lo, hi] (CLI11 lets NaN pass a Range).
CLI::Validator Bounded(double lo, double hi, const std::string& unit);

// --angles clinical|bryant (kinematics/clinical_angles.h), shared by ik, run, synth, demo.
void AddAnglesOption(CLI::App* command, std::string& angles);
AngleConvention ParseAnglesOption(const std::string& text);

// Parsers for the option mini-languages shared by synth, ik and demo. Each throws
// kinefit::InputError quoting the option and the expected form.
struct DropoutArg { std::string sensor; double t0_s, t1_s; };
DropoutArg ParseDropoutArg(const std::string& text);        // SENSOR:T0-T1
struct MisplaceArg { std::string sensor; double d_mm[3]; double r_deg[3]; };
MisplaceArg ParseMisplaceArg(const std::string& text);      // SENSOR:dx,dy,dz[:rx,ry,rz]
std::vector<std::string> SplitList(const std::string& text);  // a,b,c

}  // namespace kinefit::cli
