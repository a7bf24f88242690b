// Each subcommand lives in its own cmd_<name>.cc and registers itself on the app.
// The CLI only parses arguments into options and calls one library function.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calibrate_command.h"
#include "kinefit/ik/outputs.h"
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

// `kinefit ik`, callable from other commands (demo, run).
struct IkArgs {
  std::string model = "lower-limb", sensors, data, out, solver = "lm", weights, robust, dropout_policy = "remove", reference;
  std::string map;  // sensor map for lab files (motion/sensor_map.h)
  std::vector<std::string> locks;
  double rate_hz = 0.0, fill_gaps_s = 0.0;
  double smooth_deg = 0.0;  // > 0: constant-velocity prior on every frame with this σ
  bool realtime = false, allow_underdetermined = false;
  bool no_report = false;  // skip OUT/report.html
  // OpenSim's IK tool (opensim/ik_tool.h): a Setup_IK.xml, or an .osim --model.
  std::string setup;
  std::vector<double> time_range_s;  // --time-range T0 T1
};
struct IkRun {
  Model model;
  TrackingResult result;
  RunInfo info;
  std::optional<AngleErrors> truth;
};
IkRun RunIk(const IkArgs& args, bool print);
// The options of `ik` that tune tracking (solver, locks, weights, dropouts, report), for
// the commands that track after something else (run).
void AddTrackingOptions(CLI::App* command, IkArgs& a);
std::vector<LockSpec> ExpandLocks(const std::vector<std::string>& args);
// `kinefit run`: calibrate from a.calibrate.data into out/subject.yaml and
// out/calibration.json, then track every trial with that model (cmd_run.cc). One trial is
// tracked into `trial_out` when set, else into out; several into out/<trial name>/.
struct RunArgs {
  CalibrateArgs calibrate;
  IkArgs ik;
  std::vector<std::string> trials;
  std::string out, trial_out;
};
void RunCalibrateAndTrack(RunArgs& a);
// Writes a.out/report.html for a run that RunIk just wrote (cmd_report.cc).
void WriteRunReport(const IkArgs& a, const Model& model, const Measurements& data, const std::filesystem::path& reference,
                    bool print);

// Exit codes (documented in the README): 0 success, 1 bad input or configuration,
// 2 bad command line, 3 internal error.
constexpr int kExitInput = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInternal = 3;

// Parsers for the option mini-languages shared by synth, ik and demo. Each throws
// kinefit::InputError quoting the option and the expected form.
struct DropoutArg { std::string sensor; double t0_s, t1_s; };
DropoutArg ParseDropoutArg(const std::string& text);        // SENSOR:T0-T1
struct MisplaceArg { std::string sensor; double d_mm[3]; double r_deg[3]; };
MisplaceArg ParseMisplaceArg(const std::string& text);      // SENSOR:dx,dy,dz[:rx,ry,rz]
std::vector<std::string> SplitList(const std::string& text);  // a,b,c

}  // namespace kinefit::cli
