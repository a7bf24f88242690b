// `kinefit report DIR`: the HTML report of a tracking run (src/kinefit/report/report.h),
// and the report that `kinefit ik` and `kinefit demo` write at their end.
#include <fmt/format.h>

#include "commands.h"
#include "kinefit/report/report.h"

namespace kinefit::cli {

namespace {
struct ReportArgs {
  std::string dir, model, sensors, data, reference, normal, out;
  std::vector<double> time_range_s;
  bool force = false;
};

void PrintResult(const ReportResult& r) {
  for (const auto& n : r.notes) fmt::print("report: {}\n", n);
  fmt::print("wrote {} ({:.0f} KiB)\n", r.path.string(), static_cast<double>(r.bytes) / 1024.0);
}
}  // namespace

ReportResult WriteRunReport(const IkArgs& a, const std::filesystem::path& dir, const Model& model, const Measurements* data,
                            const std::filesystem::path& reference) {
  ReportInput in;
  in.dir = dir;
  in.model = model;
  in.data = a.data;
  in.measurements = data;
  in.reference = reference;
  return WriteReport(in);
}

void RegisterReportCommand(CLI::App& app) {
  static ReportArgs a;
  auto* c = app.add_subcommand("report", "Write DIR/report.html: plots, error tables and a 3D view of a tracking run");
  c->add_option("dir", a.dir, "Output directory of 'kinefit ik'")->required();
  c->add_option("--model", a.model, "Model the run tracked with (default: DIR/model.yaml or the one beside the measurements)");
  c->add_option("--sensors", a.sensors, "Sensor set of the run (built-in or file)");
  c->add_option("--data", a.data, "Measurements of the run (default: summary.json's \"data\")");
  c->add_option("--reference", a.reference, "Reference .mot to compare joint angles with (default: truth.mot beside the data)");
  c->add_option("--normal", a.normal, "Normative band for the gait-cycle plots: CSV of percent,<angle>_mean,<angle>_sd (docs/report.md)");
  c->add_option("-o,--out", a.out, "Report file (default: DIR/report.html)");
  c->add_option("--time-range", a.time_range_s, "T0 T1: only the run's frames from T0 to T1, seconds")->expected(2);
  c->add_flag("--force", a.force,
              "Replace the report even when it shows more than this one can (measured sensors when the data file is gone, ...)");
  c->callback([] {
    ReportInput in;
    in.dir = a.dir;
    in.model = ResolveReportModel(a.dir, a.model, a.sensors);
    in.data = a.data;
    in.reference = a.reference;
    in.normal = a.normal;
    in.out = a.out;
    in.time_range_s = a.time_range_s;
    in.keep_better_report = !a.force;
    const std::filesystem::path out = a.out.empty() ? std::filesystem::path(a.dir) / "report.html" : std::filesystem::path(a.out);
    ReportResult r;
    AddToOutputSet(a.dir, out, [&] { r = WriteReport(in); });  // a report of the set joins its manifest
    PrintResult(r);
  });
}

}  // namespace kinefit::cli
