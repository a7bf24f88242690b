#include "kinefit/results/tracking_setup.h"

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/results/weights_file.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit {

namespace {
double LockNumber(std::string_view token, const std::string& text, const std::string& what) {
  const auto v = ParseDouble(token);
  if (!v || !std::isfinite(*v)) throw InputError("--lock '" + text + "': " + what);
  return *v;
}
}  // namespace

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

TrackingOptions MakeTrackingOptions(const TrackingSettings& s, const Model& model) {
  TrackingOptions o;
  if (s.solver == "penalty") o.solver = SolverKind::kPenalty;
  else if (s.solver != "lm") throw InputError("--solver must be lm or penalty, got '" + s.solver + "'");
  o.rate_hz = s.rate_hz;
  o.realtime = s.realtime;
  o.allow_underdetermined = s.allow_underdetermined;
  o.max_gap_fill_s = s.fill_gaps_s;
  if (s.dropout_policy == "hold") o.dropout_policy = DropoutPolicy::kHold;
  else if (s.dropout_policy != "remove") throw InputError("--dropout-policy must be remove or hold");
  if (!s.robust.empty()) o.lm.robust_loss = ParseRobustLoss(s.robust);
  if (!s.weights.empty()) ApplyWeightsFile(s.weights, model, o.lm);
  if (s.smooth_deg < 0.0 || !std::isfinite(s.smooth_deg)) throw InputError("--smooth must be a positive number of degrees per frame");
  if (s.smooth_deg > 0.0) {
    o.lm.prior_always = true;
    o.lm.prior_sigma = s.smooth_deg * M_PI / 180.0;
  }
  return o;
}

TrackingInputs PrepareTrackingInputs(Model model, Measurements data, const std::string& map,
                                     const std::vector<std::string>& locks) {
  if (model.sensors().empty() && map.empty()) {
    throw InputError("model '" + model.name() + "' has no sensors: give --sensors (a built-in set such as v1-markers, or a file), or --map");
  }
  if (!locks.empty()) model = WithLocks(model, ExpandLocks(locks));
  TrackingInputs in{std::move(model), std::move(data), {}, false, {}};
  if (map.empty()) return in;
  const SensorMap m = LoadSensorMap(map);  // lab labels → the model's sensors (docs/real-data.md)
  in.map_source = m.source;
  in.data = ApplySensorMap(m, in.data, nullptr, &in.notes);
  if (in.model.sensors().empty()) {
    in.model = ModelWithMapSensors(in.model, m, in.data, &in.notes);
    in.sensors_from_map = true;
  }
  return in;
}

}  // namespace kinefit
