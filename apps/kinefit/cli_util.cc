#include <fmt/format.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "commands.h"
#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"

namespace kinefit::cli {

namespace {
double Number(std::string_view token, const std::string& option, const std::string& form) {
  const auto v = ParseDouble(token);
  if (!v || !std::isfinite(*v)) {
    throw InputError(option + ": '" + std::string(token) + "' is not a number (expected " + form + ")");
  }
  return *v;
}
}  // namespace

namespace {
std::string g_command_line;

// A word as a shell would need it quoted; control characters become spaces (one line).
std::string ShellWord(std::string w) {
  for (char& c : w) {
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./:,=+@%") == std::string::npos) {
    return w;
  }
  std::string out = "'";
  for (char c : w) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

void SetCommandLine(int argc, char** argv) {
  g_command_line.clear();
  for (int k = 0; k < argc; ++k) g_command_line += (k ? " " : "") + ShellWord(k == 0 ? "kinefit" : argv[k]);
}
const std::string& CommandLine() { return g_command_line; }

nlohmann::json TrackingProvenance(const IkArgs& a, const Model& model) {
  nlohmann::json p = nlohmann::json::object();
  p["version"] = KINEFIT_VERSION;
  p["command"] = CommandLine();
  p["model"] = model.name();
  nlohmann::json inputs = nlohmann::json::object();
  std::error_code ec;
  for (const std::string* path : {&a.setup, &a.data, &a.model, &a.sensors, &a.map, &a.weights, &a.reference}) {
    if (!path->empty() && std::filesystem::exists(*path, ec)) inputs[*path] = HashFile(*path);
  }
  p["inputs"] = inputs;  // built-in models, sensor sets and maps are named by the version
  nlohmann::json o = {{"solver", a.solver}, {"dropout_policy", a.dropout_policy}, {"fill", a.fill}};
  if (a.rate_hz > 0.0) o["rate_hz"] = a.rate_hz;
  if (a.smooth_deg > 0.0) o["smooth_deg"] = a.smooth_deg;
  if (a.fill_gaps_s > 0.0) o["fill_gaps_s"] = a.fill_gaps_s;
  if (!a.map.empty()) o["map"] = a.map;  // `kinefit report DIR` reads lab files through it
  if (a.lowpass_hz > 0.0) o["lowpass_hz"] = a.lowpass_hz;
  if (a.time_range_s.size() == 2) o["time_range_s"] = a.time_range_s;
  if (!a.robust.empty()) o["robust"] = a.robust;
  if (!a.locks.empty()) o["locks"] = a.locks;
  if (a.realtime) o["realtime"] = true;
  p["options"] = o;
  return p;
}

namespace {
int g_exit_status = 0;
const char* g_stage = "starting";
}  // namespace

int ExitStatus() { return g_exit_status; }

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }
}  // namespace

void NoteTrackingQuality(const TrackingSummary& result, bool strict) {
  if (result.stats.failed + result.stats.poor > 0 || result.doubts > 0) g_exit_status = kExitPoorFrames;
  if (strict && !result.warnings.empty()) g_exit_status = kExitPoorFrames;
  if (Interrupted()) g_exit_status = 128 + g_stop_signal;
}

void NoteFlaggedOutputs() { g_exit_status = kExitPoorFrames; }

StopOnSignals::StopOnSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, &previous_int_);
  ::sigaction(SIGTERM, &action, &previous_term_);
}

StopOnSignals::~StopOnSignals() {
  ::sigaction(SIGINT, &previous_int_, nullptr);
  ::sigaction(SIGTERM, &previous_term_, nullptr);
}

const volatile std::sig_atomic_t* StopOnSignals::flag() const { return &g_stop_signal; }

bool Interrupted() { return g_stop_signal != 0; }

namespace {
bool g_verbose = false;
const auto g_start = std::chrono::steady_clock::now();
}  // namespace

void SetVerbose(bool verbose) { g_verbose = verbose; }

const char* CurrentStage() { return g_stage; }
Stage::Stage(const char* what) : previous_(g_stage), exceptions_(std::uncaught_exceptions()) {
  g_stage = what;
  if (g_verbose) {
    fmt::print(stderr, "[{:7.2f} s] {}\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - g_start).count(), what);
  }
}

// Unwinding keeps the stage that failed, for main's message.
Stage::~Stage() {
  if (std::uncaught_exceptions() <= exceptions_) g_stage = previous_;
}

TrackingProgress FrameProgress(bool print) {
  TrackingProgress p;
  const bool tty = print && ::isatty(::fileno(stderr)) != 0;  // piped: no progress lines, unless --verbose
  if (!tty && !g_verbose) return p;
  p.every_frames = 1000;
  p.report = [tty](std::size_t done, std::size_t total) {
    if (tty && !g_verbose) {
      if (total < 10 * 1000) return;  // a short run is done before the line could be read
      fmt::print(stderr, "\rtracking: frame {} of {} ({:.0f} %)   ", done, total, 100.0 * static_cast<double>(done) / static_cast<double>(total));
      if (done + 1000 > total) fmt::print(stderr, "\r{:60}\r", "");  // the last report: the line is cleared
    } else if (done * 10 / total != (done - 1000) * 10 / total) {  // --verbose: a line per tenth
      fmt::print(stderr, "tracking: frame {} of {} ({:.0f} %)\n", done, total, 100.0 * static_cast<double>(done) / static_cast<double>(total));
    }
    std::fflush(stderr);
  };
  return p;
}

void AddAnglesOption(CLI::App* c, std::string& angles) {
  c->add_option("--angles", angles,
                "Joint-angle columns: clinical (named, mirrored left/right: hip_flexion_r, knee_angle_l, ...) or bryant "
                "(each joint's raw Bryant 1-2-3 angles, <joint>_1.._3, for comparisons with earlier results)")
      ->check(CLI::IsMember({"clinical", "bryant"}))
      ->capture_default_str();
}

AngleConvention ParseAnglesOption(const std::string& text) {
  const auto c = ParseAngleConvention(text);
  if (!c) throw InputError("--angles must be clinical or bryant, got '" + text + "'");
  return *c;
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  for (auto f : SplitAny(text, ",")) out.emplace_back(Trim(f));
  return out;
}

DropoutArg ParseDropoutArg(const std::string& text) {
  const std::string form = "SENSOR:T0-T1 in seconds, e.g. LThigh1:3.0-3.5";
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) throw InputError("--dropout '" + text + "': expected " + form);
  const std::string times = text.substr(colon + 1);
  const auto dash = times.find('-', 1);
  if (dash == std::string::npos) throw InputError("--dropout '" + text + "': expected " + form);
  DropoutArg d{text.substr(0, colon), Number(times.substr(0, dash), "--dropout", form),
               Number(times.substr(dash + 1), "--dropout", form)};
  if (!(d.t0_s <= d.t1_s)) throw InputError("--dropout '" + text + "': T0 must not be after T1");
  return d;
}

MisplaceArg ParseMisplaceArg(const std::string& text) {
  const std::string form = "SENSOR:dx,dy,dz[:rx,ry,rz] in mm and degrees, segment frame, e.g. LFoot2:30,0,0";
  const auto parts = SplitEach(text, ':');
  if (parts.size() < 2 || parts.size() > 3 || parts[0].empty()) throw InputError("--misplace '" + text + "': expected " + form);
  MisplaceArg m{std::string(parts[0]), {0, 0, 0}, {0, 0, 0}};
  for (std::size_t p = 1; p < parts.size(); ++p) {
    const auto xyz = SplitEach(parts[p], ',');
    if (xyz.size() != 3) throw InputError("--misplace '" + text + "': expected " + form);
    for (int k = 0; k < 3; ++k) {
      const double v = Number(xyz[k], "--misplace", form), bound = p == 1 ? 1e3 : 180.0;  // mm, degrees
      if (std::abs(v) > bound) throw InputError(fmt::format("--misplace '{}': |{}| must be at most {:g} ({})", text, v, bound, form));
      (p == 1 ? m.d_mm : m.r_deg)[k] = v;
    }
  }
  return m;
}

}  // namespace kinefit::cli
