#include "kinefit/results/sinks.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/ik/trial_stream.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

namespace {
constexpr std::size_t kFlushBytes = std::size_t(1) << 18;  // a file's buffer is written out at 256 KiB
constexpr const char* kMotRows = ".joint_angles.mot.rows";  // the .mot's rows until its header can be written
}  // namespace

struct TrackingSink::File {
  explicit File(const std::filesystem::path& path) : out(path) { buffer.reserve(kFlushBytes + 4096); }
  void MaybeFlush() {
    if (buffer.size() >= kFlushBytes) Flush();
  }
  void Flush() {
    out.Write(buffer);
    buffer.clear();  // keeps its capacity: no allocation per frame
  }
  AtomicFileWriter out;
  std::string buffer;
};

TrackingSink::TrackingSink(const std::filesystem::path& dir, const Model& model, const RunInfo& info)
    : dir_(dir), model_(model), columns_(AngleColumnsFor(model, info.angles)), fill_(info.fill) {
  CheckOutputNames(model);
  mot_.name = "kinefit joint angles";
  mot_.in_degrees = true;
  mot_.labels = columns_.labels;
  if (!info.run_id.empty()) mot_.header.emplace_back("kinefit_run", info.run_id);
  mot_.header.emplace_back("kinefit_angles", std::string(ToString(columns_.convention)));
  for (const auto& [key, value] : info.provenance.items()) {
    mot_.header.emplace_back("kinefit_" + key, value.is_string() ? value.get<std::string>() : value.dump());
  }
  (void)io::FormatStoHeader(mot_, 0);  // refuses labels and header lines the .mot cannot hold, before any work
  row_.resize(static_cast<Eigen::Index>(columns_.labels.size()));

  for (const char* name : {kMotRows, "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv", "frames.csv"}) {
    files_.push_back(std::make_unique<File>(dir / name));
  }
  const std::string provenance = ProvenanceComment(info);  // the first line of every CSV
  for (std::size_t k = 1; k < files_.size(); ++k) files_[k]->buffer = provenance;
  std::string& csv = files_[1]->buffer;
  csv += "time";
  for (const auto& l : columns_.labels) csv += "," + l;
  csv += "\n";
  std::string& poses = files_[2]->buffer;
  poses += "time";
  for (const Segment& s : model.segments()) poses += fmt::format(",{0}_x,{0}_y,{0}_z,{0}_qw,{0}_qx,{0}_qy,{0}_qz", s.name);
  poses += "\n";
  std::string& errors = files_[3]->buffer;
  errors += "time";
  for (const Sensor& s : model.sensors()) {
    if (MeasuresPosition(s.kind)) errors += "," + s.name + "_position_error_m";
    if (MeasuresOrientation(s.kind)) errors += "," + s.name + "_orientation_error_deg";
  }
  errors += "\n";
  files_[4]->buffer +=
      "time,iterations,termination,cost,residual_rms_m,max_position_error_m,max_orientation_error_deg,max_joint_gap_m,"
      "solve_us,met_budget,reinitialised,failed,poor,underdetermined,gap_filled,downweighted,filled\n";
}

TrackingSink::~TrackingSink() {
  if (finished_) return;
  std::error_code ec;
  std::filesystem::remove(dir_ / kMotRows, ec);  // committed rows of a .mot that never got its header
}

void TrackingSink::Add(const FrameResult& x, const State& state, const std::vector<Pose>& X,
                       std::span<const double> position_error_m, std::span<const double> orientation_error_rad) {
  CalcAngleRow(model_, columns_, state, X, row_);
  for (std::size_t k = 0; k < columns_.labels.size(); ++k) {
    if (columns_.is_angle[k]) row_[static_cast<Eigen::Index>(k)] *= kDegPerRad;
  }
  // Flagged frames: the tracker's (held) posture, or with FillPolicy::kNaN rows of NaN.
  const bool filled = x.failed || x.underdetermined, blank = filled && fill_ == FillPolicy::kNaN;
  if (blank) {
    row_.setConstant(std::numeric_limits<double>::quiet_NaN());
    io::AppendStoNaNRow(files_[0]->buffer, mot_, frames_, x.time_s, previous_t_);
  } else {
    io::AppendStoRow(files_[0]->buffer, mot_, frames_, x.time_s, previous_t_, row_.data(), 1);
  }

  auto out = [&](int file) { return std::back_inserter(files_[static_cast<std::size_t>(file)]->buffer); };
  fmt::format_to(out(1), "{:.10g}", x.time_s);
  for (Eigen::Index k = 0; k < row_.size(); ++k) {
    if (blank) files_[1]->buffer += ",NaN";
    else fmt::format_to(out(1), ",{:.10g}", row_[k]);
  }
  files_[1]->buffer += '\n';

  fmt::format_to(out(2), "{:.10g}", x.time_s);
  for (const Pose& P : X) {
    const Quat q = QuatFromMatrix(P.R);
    if (blank) files_[2]->buffer += ",NaN,NaN,NaN,NaN,NaN,NaN,NaN";
    else fmt::format_to(out(2), ",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", P.p.x(), P.p.y(), P.p.z(), q.w(), q.x(), q.y(), q.z());
  }
  files_[2]->buffer += '\n';

  // An empty cell where the sensor had no sample or does not measure that quantity.
  auto cell = [&](double v) {
    files_[3]->buffer += ',';
    if (v >= 0.0) fmt::format_to(out(3), "{:.9g}", v);
  };
  fmt::format_to(out(3), "{:.10g}", x.time_s);
  for (std::size_t s = 0; s < model_.sensors().size(); ++s) {
    if (MeasuresPosition(model_.sensors()[s].kind)) cell(position_error_m[s]);
    if (MeasuresOrientation(model_.sensors()[s].kind)) {
      const double o = orientation_error_rad[s];
      cell(o >= 0.0 ? o * kDegPerRad : -1.0);
    }
  }
  files_[3]->buffer += '\n';

  fmt::format_to(out(4), "{:.10g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3f},{:d},{:d},{:d},{:d},{:d},{:d},{},{:d}\n", x.time_s,
                 x.report.iterations, ToString(x.report.termination), x.report.cost, x.report.residual_rms_m,
                 x.report.max_position_error_m, x.report.max_orientation_error_rad * kDegPerRad, x.report.max_joint_gap_m,
                 x.solve_us, x.met_budget, x.reinitialised, x.failed, x.poor, x.underdetermined, x.gap_filled,
                 x.report.num_downweighted, filled);
  for (auto& f : files_) f->MaybeFlush();
  previous_t_ = x.time_s;
  ++frames_;
}

std::vector<std::filesystem::path> TrackingSink::Finish(const TrackingSummary& summary, const RunInfo& info,
                                                        const AngleErrors* truth) {
  for (auto& f : files_) {
    f->Flush();
    f->out.Commit();
  }
  // The .mot: its header (which counts the rows) and then the rows, copied a block at a time.
  {
    AtomicFileWriter mot(dir_ / "joint_angles.mot");
    mot.Write(io::FormatStoHeader(mot_, frames_));
    std::ifstream rows(dir_ / kMotRows, std::ios::binary);
    std::string block(kFlushBytes, '\0');
    while (rows) {
      rows.read(block.data(), static_cast<std::streamsize>(block.size()));
      mot.Write(std::string_view(block.data(), static_cast<std::size_t>(rows.gcount())));
    }
    if (rows.bad()) throw ResourceError((dir_ / kMotRows).string() + ": cannot read back the joint-angle rows");
    mot.Commit();
  }
  std::filesystem::remove(dir_ / kMotRows);
  finished_ = true;

  WriteSummaryJson(dir_ / "summary.json", SummaryJson(model_, summary, info, truth));
  std::vector<std::filesystem::path> written;
  for (const char* name : {"joint_angles.mot", "joint_angles.csv", "segment_poses.csv", "sensor_errors.csv", "frames.csv",
                           "summary.json"}) {
    written.push_back(dir_ / name);
  }
  return written;
}

namespace {
// The frames `next` gives (at most `num_frames`, first at t_first_s) tracked into the sink
// and the comparison, until the end or a signal; then the summary and the files.
template <class NextFrame>
StreamedRun TrackIntoSink(const std::filesystem::path& dir, const Model& model, const RunInfo& info,
                          const io::NumericTable* reference, const volatile std::sig_atomic_t* stop, const TrackingProgress* progress, Tracker& tracker,
                          std::size_t num_frames, double t_first_s, double duration_s, NextFrame&& next) {
  std::optional<AngleComparison> compare;
  if (reference) compare.emplace(model, *reference);

  TrackingSink sink(dir, model, info);
  std::size_t f = 0;
  double t_last_s = t_first_s;
  TrackerFrame frame;
  for (; f < num_frames && !(stop && *stop) && next(frame); ++f) {
    const FrameResult& fr = tracker.Step(frame);
    sink.Add(fr, tracker.state(), tracker.X_world_segment(), tracker.position_error_m(), tracker.orientation_error_rad());
    if (compare) compare->Add(fr.time_s, tracker.state(), tracker.X_world_segment());
    t_last_s = frame.time_s;
    if (progress && progress->every_frames > 0 && (f + 1) % progress->every_frames == 0) progress->report(f + 1, num_frames);
  }
  StreamedRun run;
  if (f < num_frames) {
    tracker.Warn(fmt::format("interrupted by a signal after {} of {} frames ({:.3f} s of {:.3f} s): the outputs hold those "
                             "frames only",
                             f, num_frames, f > 0 ? t_last_s - t_first_s : 0.0, duration_s),
                 true);
  }
  run.summary = tracker.Finish();
  run.summary.interrupted = f < num_frames;
  run.info = info;
  run.info.duration_s = t_last_s - t_first_s;
  run.info.rate_hz = f > 1 ? static_cast<double>(f - 1) / run.info.duration_s : 0.0;
  if (compare && f > 0) run.truth = compare->Result();
  sink.Finish(run.summary, run.info, run.truth ? &*run.truth : nullptr);
  return run;
}
}  // namespace

StreamedRun TrackToFiles(const std::filesystem::path& dir, const Model& model, const Measurements& data,
                         const TrackingOptions& options, const RunInfo& info, const io::NumericTable* reference,
                         const volatile std::sig_atomic_t* stop, const TrackingProgress* progress) {
  Tracker tracker;
  std::vector<bool> gap_filled;
  const Measurements m = StartTracking(model, data, options, tracker, gap_filled);
  const std::size_t ns = m.num_sensors();
  std::size_t f = 0;
  return TrackIntoSink(dir, model, info, reference, stop, progress, tracker, m.num_frames(), m.time_s.front(), m.duration_s(),
                       [&](TrackerFrame& frame) {
                         frame = {m.time_s[f], std::span<const Sample>(&m.samples[f * ns], ns), gap_filled[f]};
                         ++f;
                         return true;
                       });
}

StreamedRun TrackToFiles(const std::filesystem::path& dir, const Model& model, FrameBlocks& blocks,
                         const ScannedTrial& trial, const TrackingOptions& options, const RunInfo& info,
                         const io::NumericTable* reference, const volatile std::sig_atomic_t* stop,
                         const TrackingProgress* progress) {
  Tracker tracker;
  StartTracking(model, trial, options, tracker);
  PreparedFrames frames(model, blocks, options);
  return TrackIntoSink(dir, model, info, reference, stop, progress, tracker, trial.frames, trial.first_time_s,
                       trial.last_time_s - trial.first_time_s, [&](TrackerFrame& frame) { return frames.Next(frame); });
}

}  // namespace kinefit
