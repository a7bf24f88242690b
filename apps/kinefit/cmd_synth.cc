#include <fmt/format.h>

#include "commands.h"
#include "kinefit/common/output_set.h"
#include "kinefit/model/model_file.h"
#include "kinefit/math/units.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/synth/synth.h"

namespace kinefit::cli {

namespace {
struct SynthArgs {
  std::string model = "lower-limb", sensors, motion = "sit-down", out, angles = "clinical";
  double rate_hz = 50.0, noise_mm = 0.0, noise_deg = 0.0;
  std::vector<std::string> dropouts, misplacements, without;
  uint64_t seed = 1;
};

void RunSynth(const SynthArgs& a) {
  OutputSet set(a.out, "synth");  // an unusable location fails here, before the work
  // Without --sensors: the model file's own sensors (a calibrated or virtual subject), or
  // the thesis's 15 markers for a model that has none.
  Model model = opensim::LoadAnyModel(a.model, a.sensors);
  std::string sensors = a.sensors.empty() ? "the model's own sensors" : a.sensors;
  if (model.sensors().empty() && a.sensors.empty()) {
    model = opensim::LoadAnyModel(a.model, "v1-markers");
    sensors = "v1-markers";
  }
  const MotionCurves motion = LoadMotion(a.motion, model, a.rate_hz);
  SynthOptions o;
  o.noise_position_m = a.noise_mm * 1e-3;
  o.noise_orientation_rad = a.noise_deg * kRadPerDeg;
  o.seed = a.seed;
  for (const auto& d : a.dropouts) {
    const DropoutArg x = ParseDropoutArg(d);
    o.dropouts.push_back({x.sensor, x.t0_s, x.t1_s});
  }
  for (const auto& m : a.misplacements) {
    const MisplaceArg x = ParseMisplaceArg(m);
    o.misplacements.push_back({x.sensor, Vec3(x.d_mm[0], x.d_mm[1], x.d_mm[2]) * 1e-3,
                               Vec3(x.r_deg[0], x.r_deg[1], x.r_deg[2]) * kRadPerDeg});
  }
  for (const auto& w : a.without) {
    for (const auto& name : SplitList(w)) o.without.push_back(name);
  }
  const SynthResult r = Synthesize(model, motion, o);
  const auto written = WriteSynthOutputs(set.staging(), model, r, ParseAnglesOption(a.angles));
  set.Commit();
  fmt::print("synth: {} sensors x {} frames at {:g} Hz ({:.2f} s) of '{}' on {} ({})\n", r.measurements.num_sensors(),
             r.measurements.num_frames(), a.rate_hz, r.measurements.duration_s(), a.motion, model.name(), sensors);
  for (const auto& p : written) fmt::print("  wrote {}\n", set.FinalPath(p).string());
}
}  // namespace

void RegisterSynthCommand(CLI::App& app) {
  static SynthArgs a;
  auto* c = app.add_subcommand("synth", "Write virtual measurements of a reference motion and its ground truth (to try and test ik and calibrate)");
  c->add_option("--model", a.model, "Built-in model or model file")->capture_default_str();
  c->add_option("--sensors", a.sensors, "Built-in sensor set or sensor-set file (default: the model's own, else v1-markers)");
  c->add_option("--motion", a.motion, "Built-in motion (sit-down, walk, calib-hips, calib-knees, calib-ankles, calib-all) or .mot file")
      ->capture_default_str();
  c->add_option("--rate", a.rate_hz, "Sampling rate, Hz")->capture_default_str()->check(Bounded(1.0, kMaxRate_hz, "Hz"));
  c->add_option("-o,--out", a.out, "Output directory")->required();
  c->add_option("--noise-mm", a.noise_mm, "Gaussian position noise, mm (sigma per coordinate)")->check(Bounded(0.0, 1e3, "mm"));
  c->add_option("--noise-deg", a.noise_deg, "Gaussian orientation noise, degrees (sigma per axis)")->check(Bounded(0.0, 180.0, "degrees"));
  c->add_option("--dropout", a.dropouts, "SENSOR:T0-T1 — quality 0 in that interval (repeatable)");
  c->add_option("--misplace", a.misplacements,
                "SENSOR:dx,dy,dz[:rx,ry,rz] — mm and degrees in the segment frame: the data no longer match the "
                "model's placement (repeatable)");
  c->add_option("--without", a.without, "SENSOR[,SENSOR...] — leave these sensors out of the data");
  c->add_option("--seed", a.seed, "Random seed (noise)")->capture_default_str();
  AddAnglesOption(c, a.angles);  // truth.mot in the columns ik will write
  c->callback([] { RunSynth(a); });
}

}  // namespace kinefit::cli
