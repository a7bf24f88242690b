// `kinefit batch`: every subject and trial of a dataset (src/kinefit/batch/batch.h).
//
//   kinefit batch MANIFEST.yaml|DIR -o OUT [--jobs N]
//
// The subjects' `calibrate:` and `ik:` options are parsed here with the very definitions
// of `kinefit calibrate` and `kinefit ik`, so they mean the same and fail the same way.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <unistd.h>

#include "calibrate_command.h"
#include "commands.h"
#include "kinefit/batch/batch.h"
#include "kinefit/common/error.h"

namespace kinefit::cli {

namespace {

struct BatchArgs {
  std::string source, out;
  int jobs = 0;
  bool no_report = false, quiet = false;
};

// `words` through a parser `add` fills; errors name where the subject was defined.
void ParseWords(const std::vector<std::string>& words, const std::string& what, const std::string& origin,
                const std::function<void(CLI::App*)>& add) {
  CLI::App parser{what};
  add(&parser);
  std::vector<std::string> reversed(words.rbegin(), words.rend());  // CLI11 takes them last first
  try {
    parser.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw InputError(fmt::format("{}: {} options: {} (the options of `kinefit {}`)", origin, what, e.what(), what));
  }
}

batch::SubjectSettings ParseSubject(const batch::SubjectSource& s, bool no_report) {
  CalibrateArgs c;
  ParseWords(s.calibrate_options, "calibrate", s.origin, [&](CLI::App* p) { AddCalibrationOptions(p, c); });
  IkArgs ik;
  ParseWords(s.ik_options, "ik", s.origin, [&](CLI::App* p) {
    AddTrackingOptions(p, ik);
    p->add_option("--time-range", ik.time_range_s)->expected(2);
  });
  if (!ik.reference.empty()) throw InputError(s.origin + ": ik options: --reference is not taken by batch (a synth folder's truth.mot is used)");
  batch::SubjectSettings out;
  out.calibration = c;
  out.accept_problems = c.accept_problems;
  static_cast<TrackingSettings&>(out.tracking) = ik;
  out.tracking.angles = ParseAnglesOption(ik.angles);
  out.tracking.lowpass_hz = ik.lowpass_hz;
  out.tracking.time_range_s = ik.time_range_s;
  out.tracking.no_report = ik.no_report || no_report;
  MakeCalibrationOptions(out.calibration, std::vector<std::string>(s.calibration.size(), "exercise"));  // fails now, not per subject
  return out;
}

void RunBatchCommand(const BatchArgs& a) {
  const batch::Dataset dataset = batch::ReadDataset(a.source);
  std::vector<batch::SubjectSettings> settings;
  std::size_t trials = 0;
  for (const auto& s : dataset.subjects) {
    settings.push_back(ParseSubject(s, a.no_report));
    trials += s.trials.size();
  }
  batch::BatchOptions o;
  o.out = a.out;
  o.jobs = a.jobs;
  o.provenance = {{"version", KINEFIT_VERSION}, {"command", CommandLine()}};
  const bool tty = !a.quiet && ::isatty(::fileno(stderr)) != 0;  // piped: no progress lines
  if (tty) {
    o.progress = [](const batch::Progress& p) {
      std::fprintf(stderr, "\r\033[K[%d/%d] %.0f s, about %.0f s left  %s", p.done, p.total, p.elapsed_s, p.eta_s, p.last.c_str());
      std::fflush(stderr);
    };
  }
  if (!a.quiet) fmt::print("{}: {} subject(s), {} trial(s) into {}\n", a.source, dataset.subjects.size(), trials, a.out);
  const batch::BatchResult r = batch::RunBatch(dataset, settings, o);
  if (tty) std::fprintf(stderr, "\r\033[K");
  for (const auto& row : r.rows) {
    if (row.status == batch::TrialStatus::kFailed) fmt::print(stderr, "failed: {}/{}: {}\n", row.subject, row.trial, row.message);
  }
  if (!a.quiet) {
    fmt::print("{} trial(s): {} ok, {} flagged, {} failed; {} finished earlier and skipped; {:.1f} s on {} thread(s)\n",
               r.rows.size(), r.ok, r.flagged, r.failed, r.resumed, r.wall_s, r.threads);
    fmt::print("wrote {}/summary.csv and {}/index.html\n", a.out, a.out);
  }
  if (r.failed + r.flagged > 0) NoteFlaggedOutputs();
}

}  // namespace

void RegisterBatchCommand(CLI::App& app) {
  const auto args = std::make_shared<BatchArgs>();
  BatchArgs& a = *args;
  auto* c = app.add_subcommand("batch", "Calibrate and track every subject and trial of a dataset, in parallel threads (resumable)");
  c->add_option("source", a.source, "A manifest (YAML) or a dataset folder: DIR/<subject>/{static.*, calibration/, trials/} (docs/scale.md)")
      ->required();
  c->add_option("-o,--out", a.out, "Output folder: <subject>/calibration/, <subject>/<trial>/, summary.csv, index.html")->required();
  c->add_option("-j,--jobs", a.jobs, "Threads (default: one per core)")->check(CLI::Range(1, 1024));
  c->add_flag("--no-report", a.no_report, "Write no report.html per trial");
  c->add_flag("-q,--quiet", a.quiet, "Print only failures (on stderr)");
  c->callback([args] { RunBatchCommand(*args); });
}

}  // namespace kinefit::cli
