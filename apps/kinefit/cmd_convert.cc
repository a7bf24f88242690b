// `kinefit convert IN OUT`: measurement files from one format to another (C3D, TRC,
// OpenSense quaternions, kinefit measurements), optionally through a sensor map.
#include <fmt/format.h>

#include "commands.h"
#include "kinefit/common/text.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit::cli {

void RegisterConvertCommand(CLI::App& app) {
  static std::string in, out;
  static ConvertOptions o;
  auto* c = app.add_subcommand(
      "convert", "Convert measurement files by extension: .c3d, .trc, .sto (OpenSense quaternions), .tsv (kinefit)");
  c->add_option("in", in, "Input: .c3d, .trc, .sto (DataType=Quaternion), .tsv or a 'kinefit synth' directory")->required();
  c->add_option("out", out,
                "Output: .trc (markers), .c3d (points), .tsv (kinefit measurements), .sto (OpenSense; from a C3D its "
                "analogs), .mot (a C3D's GRF), or a directory with --to opensim")
      ->required();
  c->add_option("--map", o.map,
                "Sensor map (built-in: " + Join(BuiltinSensorMaps()) + ", or a file): rename, select, combine sensors");
  c->add_option("--every", o.every, "Keep every Nth frame (and the last; C3D output: multiples of N only)")
      ->capture_default_str();
  c->add_option("--units", o.trc_units, "Units of a TRC output: mm, cm or m")->capture_default_str();
  c->add_option("--to", o.to,
                "opensim: OUT is a directory for STEM.trc, STEM_grf.mot + STEM_grf.xml (ExternalLoads), "
                "STEM_analog.sto and STEM_events.csv from a C3D");
  c->add_option("--time-range", o.time_range_s, "T0 T1: only the frames from T0 to T1, seconds")->expected(2);
  c->add_option("--grf-point", o.grf_point, "Point of the GRF in .mot outputs: origin (plate centre) or cop")
      ->capture_default_str();
  c->add_option("--loads-body", o.loads_bodies,
                "With --to opensim: PLATE=BODY applies plate PLATE's force to BODY (default: the foot the markers put "
                "on it, calcn_l or calcn_r)");
  c->callback([] {
    const ConvertSummary s = ConvertLabFile(in, out, o);
    for (const auto& w : s.warnings) fmt::print(stderr, "warning: {}\n", w);
    for (const auto& n : s.notes) fmt::print("note: {}\n", n);
    fmt::print("{} -> {}: {} of {} frames, {} sensors, wrote {}\n", ToString(s.from), s.to, s.frames_out, s.frames_in,
               s.sensors_out, s.written.size() > 1 ? fmt::format("{} files in {}", s.written.size(), out) : out);
  });
}

}  // namespace kinefit::cli
