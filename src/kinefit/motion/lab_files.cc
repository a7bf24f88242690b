#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/measurement_blocks.h"
#include "kinefit/io/trc_reader.h"
#include "kinefit/io/c3d_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/io/opensim_export.h"
#include "kinefit/io/sto.h"
#include "kinefit/math/so3.h"
#include "kinefit/motion/filter.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// `first` is the index of t[0] in the whole trial, `previous` (when first > 0) the time before it.
void CheckTimes(const std::vector<double>& t, const char* what, std::size_t first = 0, double previous = 0.0) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::size_t frame = first + i;  // 0-based in the trial
    if (!std::isfinite(t[i])) throw InputError(fmt::format("{} frame {}: time {} is not a number", what, frame + 1, t[i]));
    const double before = i > 0 ? t[i - 1] : previous;
    if (frame > 0 && !(t[i] > before)) {
      throw InputError(fmt::format("{} frame {}: time {} s does not increase (frame {}: {} s); kinefit needs strictly "
                                   "increasing times",
                                   what, frame + 1, t[i], frame, before));
    }
  }
}

// Positions given as frames × 3·sensors (NaN = missing) as position sensors.
Measurements FromPoints(const std::vector<std::string>& names, const std::vector<double>& time_s,
                        const Eigen::MatrixXd& xyz_m, const char* what, std::size_t first = 0, double previous = 0.0) {
  if (static_cast<std::size_t>(xyz_m.rows()) != time_s.size() ||
      static_cast<std::size_t>(xyz_m.cols()) != 3 * names.size()) {
    throw InputError(fmt::format("{}: coordinates are {}x{}, expected {} frames x 3·{} markers", what, xyz_m.rows(),
                                 xyz_m.cols(), time_s.size(), names.size()));
  }
  CheckTimes(time_s, what, first, previous);
  Measurements m;
  m.sensor_names = names;
  m.kinds.assign(names.size(), SensorKind::kPosition);
  m.time_s = time_s;
  m.samples.assign(time_s.size() * names.size(), Sample{0.0, Vec3::Zero(), Mat3::Identity()});
  for (std::size_t f = 0; f < time_s.size(); ++f) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      const Vec3 p = xyz_m.block<1, 3>(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(3 * k)).transpose();
      if (!p.allFinite()) continue;
      Sample& s = m.at(f, k);
      s.quality = 1.0;
      s.p_world = p;
    }
  }
  return m;
}

void RequireC3dRate(const io::C3dFile& file) {
  if (!(file.point_rate_hz > 0.0) || !std::isfinite(file.point_rate_hz)) {
    throw InputError(fmt::format("C3D point rate is {} Hz: frame times are undefined", file.point_rate_hz));
  }
}

// The times of `frames` frames from the file's frame `first` (0-based).
std::vector<double> C3dTimes(const io::C3dFile& file, std::size_t first, std::size_t frames, std::vector<double>&& t = {}) {
  RequireC3dRate(file);
  t.resize(frames);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = (static_cast<double>(file.first_frame) - 1.0 + static_cast<double>(first + i)) / file.point_rate_hz;
  }
  return std::move(t);
}
std::vector<double> C3dTimes(const io::C3dFile& file) { return C3dTimes(file, 0, static_cast<std::size_t>(file.num_frames())); }

// A point with a negative residual is invalid, whatever its coordinates.
void InvalidByResidual(const Eigen::MatrixXd& residuals, Measurements& m) {
  if (static_cast<std::size_t>(residuals.rows()) != m.num_frames() || static_cast<std::size_t>(residuals.cols()) != m.num_sensors()) return;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t k = 0; k < m.num_sensors(); ++k) {
      if (residuals(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) < 0.0) m.at(f, k).quality = 0.0;
    }
  }
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Does the .sto's header (before endheader) say DataType=Quaternion?
bool IsQuaternionSto(std::string_view text) {
  for (const auto line : SplitEach(text.substr(0, std::min<std::size_t>(text.size(), 1u << 16)), '\n')) {
    const std::string_view l = Trim(line);
    if (l == "endheader") return false;
    const auto eq = l.find('=');
    if (eq != std::string_view::npos && Lower(std::string(Trim(l.substr(0, eq)))) == "datatype") {
      return Lower(std::string(Trim(l.substr(eq + 1)))) == "quaternion";
    }
  }
  return false;
}

double RateOr(double rate_hz, const Measurements& m, const char* what) {
  const double r = rate_hz > 0.0 ? rate_hz : m.rate_hz();
  if (!(r > 0.0)) {
    throw InputError(fmt::format("{} needs a frame rate, and a single frame without a declared rate has none", what));
  }
  return r;
}

}  // namespace

Measurements MeasurementsFromMarkers(const io::MarkerTable& table) {
  return FromPoints(table.marker_names, table.time_s, table.xyz_m, "TRC");
}

Measurements MeasurementsFromC3d(const io::C3dFile& file) {
  Measurements m = FromPoints(file.point_labels, C3dTimes(file), file.points_m, "C3D");
  InvalidByResidual(file.residuals, m);
  for (const auto& e : file.events) m.events.push_back({e.context, e.label, e.time_s});
  return m;
}

Measurements MeasurementsFromOrientations(const io::OrientationTable& table, const Mat3& R_world_file) {
  if (table.q.size() != table.time_s.size() * table.labels.size()) {
    throw InputError(fmt::format("OpenSense table: {} quaternions, expected {} frames x {} sensors", table.q.size(),
                                 table.time_s.size(), table.labels.size()));
  }
  CheckTimes(table.time_s, "OpenSense");
  Measurements m;
  m.sensor_names = table.labels;
  m.kinds.assign(table.labels.size(), SensorKind::kOrientation);
  m.time_s = table.time_s;
  m.samples.resize(table.q.size());
  for (std::size_t f = 0; f < table.time_s.size(); ++f) {
    for (std::size_t k = 0; k < table.labels.size(); ++k) {
      Sample& s = m.at(f, k);
      s.quality = 1.0;
      s.R_world = Orthonormalize(R_world_file * MatrixFromQuat(table.at(f, k)));
    }
  }
  return m;
}

std::string_view ToString(LabFormat f) {
  switch (f) {
    case LabFormat::kKinefit: return "kinefit measurements";
    case LabFormat::kC3d: return "C3D";
    case LabFormat::kTrc: return "TRC";
    case LabFormat::kOpenSense: return "OpenSense quaternions";
  }
  return "?";
}

namespace {
// A directory given as measurements must be one `kinefit synth` wrote; otherwise the
// message lists the lab files in it, which is what the user probably meant.
void RequireSynthDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir / "measurements.tsv", ec)) return;
  std::vector<std::string> found;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string ext = Lower(e.path().extension().string());
    if (ext == ".c3d" || ext == ".trc" || ext == ".sto" || ext == ".tsv") found.push_back(e.path().filename().string());
  }
  std::sort(found.begin(), found.end());
  constexpr std::size_t kListed = 12;
  const std::size_t more = found.size() > kListed ? found.size() - kListed : 0;
  found.resize(std::min(found.size(), kListed));
  throw InputError::InFile(dir.string(), "a directory, but not one written by 'kinefit synth' (it holds no measurements.tsv); " +
                                             (found.empty() ? std::string("it holds no lab files (.c3d, .trc, .sto, .tsv) either")
                                                            : "lab files in it: " + Join(found) +
                                                                  (more ? fmt::format(" and {} more", more) : "")) +
                                             ". Give one measurement file to --data");
}
}  // namespace

LabData LoadLabData(const std::filesystem::path& path) {
  LabData d;
  const std::string file = path.string();
  const std::string ext = Lower(path.extension().string());
  auto take_warnings = [&](const std::vector<std::string>& w) {
    for (const auto& x : w) d.warnings.push_back(file + ": warning: " + x);
  };
  // The readers name the file in their own errors; the conversions do not, so add it.
  auto convert = [&](auto&& f) {
    try {
      d.measurements = f();
    } catch (const InputError& e) {
      throw InputError::InFile(file, e.what());
    }
  };
  // A FIFO would block for ever, a link loop throw deep inside; a missing file is named below.
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec))) {
    throw InputError::InFile(file, "no such file or directory");
  }
  RequireFileOrDirectory(path);
  if (std::filesystem::is_directory(path)) RequireSynthDirectory(path);
  if (std::filesystem::is_directory(path) || ext == ".tsv") {
    d.format = LabFormat::kKinefit;
    d.measurements = ReadMeasurements(path);
    d.rate_hz = d.measurements.rate_hz();
  } else if (ext == ".c3d") {
    d.format = LabFormat::kC3d;
    const io::C3dFile c3d = io::ReadC3d(path);
    take_warnings(c3d.warnings);
    convert([&] { return MeasurementsFromC3d(c3d); });
    d.rate_hz = c3d.point_rate_hz;
  } else if (ext == ".trc") {
    d.format = LabFormat::kTrc;
    const io::MarkerTable trc = io::ReadTrc(path);
    take_warnings(trc.warnings);
    convert([&] { return MeasurementsFromMarkers(trc); });
    d.rate_hz = trc.data_rate_hz;
  } else if (ext == ".sto" || ext == ".mot") {
    const std::string text = ReadFile(path);
    if (ext == ".mot" || !IsQuaternionSto(text)) {
      throw InputError::InFile(file, "an OpenSim table of numbers (joint angles, forces), not sensor measurements: "
                                     "kinefit reads .sto files with DataType=Quaternion (OpenSense IMU orientations) "
                                     "as measurements; give joint angles to 'kinefit ik --reference'");
    }
    d.format = LabFormat::kOpenSense;
    const io::OrientationTable q = io::ParseOpenSenseQuaternions(text, file);
    take_warnings(q.warnings);
    convert([&] { return MeasurementsFromOrientations(q); });
    d.rate_hz = q.rate_hz;
  } else {
    throw InputError::InFile(file, "unknown measurement format '" + ext +
                                       "': kinefit reads .c3d, .trc, .sto (OpenSense quaternions, DataType=Quaternion), "
                                       ".tsv (kinefit measurements) or a directory written by 'kinefit synth'");
  }
  if (d.format != LabFormat::kKinefit) {
    std::vector<std::string> dropped;
    DropImplausibleSamples(d.measurements, &dropped);
    take_warnings(dropped);
  }
  if (d.measurements.num_frames() == 0) throw InputError::InFile(file, "the file holds no frames");
  if (d.measurements.num_sensors() == 0) throw InputError::InFile(file, "the file holds no sensors (no labels)");
  return d;
}

Measurements LoadMeasurements(const std::filesystem::path& path, std::vector<std::string>* warnings) {
  LabData d = LoadLabData(path);
  if (warnings) warnings->insert(warnings->end(), d.warnings.begin(), d.warnings.end());
  return std::move(d.measurements);
}

namespace {

class TrcBlocks final : public FrameBlocks {
 public:
  TrcBlocks(const std::filesystem::path& path, std::size_t frames_per_block)
      : file_(path.string()), reader_(path), per_block_(std::max<std::size_t>(1, frames_per_block)) {
    sensors_ = FromPoints(reader_.header().marker_names, {}, Eigen::MatrixXd(0, 3 * reader_.header().num_markers()), "TRC");
    Rewind();
  }
  const Measurements& sensors() const override { return sensors_; }
  void Rewind() override {
    reader_.Rewind();
    drop_.Reset(sensors_.num_sensors());
    frames_ = 0;
    previous_t_ = 0.0;
  }
  bool Next(Measurements& block) override {
    if (!reader_.Next(rows_, per_block_)) {
      // LoadLabData's checks of the whole file, in its order.
      if (frames_ == 0) throw InputError::InFile(file_, "the file holds no frames");
      if (sensors_.num_sensors() == 0) throw InputError::InFile(file_, "the file holds no sensors (no labels)");
      return false;
    }
    try {
      block = FromPoints(sensors_.sensor_names, rows_.time_s, rows_.xyz_m, "TRC", frames_, previous_t_);
    } catch (const InputError& e) {
      throw InputError::InFile(file_, e.what());
    }
    drop_.Drop(block);
    frames_ += block.num_frames();
    previous_t_ = block.time_s.back();
    return true;
  }
  std::vector<std::string> Warnings() const override {
    std::vector<std::string> out;
    for (const auto& w : reader_.warnings()) out.push_back(file_ + ": warning: " + w);
    for (const auto& w : drop_.Warnings(sensors_.sensor_names)) out.push_back(file_ + ": warning: " + w);
    return out;
  }

 private:
  std::string file_;
  io::TrcReader reader_;
  std::size_t per_block_;
  Measurements sensors_;
  io::MarkerTable rows_;
  ImplausibleSamples drop_;
  std::size_t frames_ = 0;
  double previous_t_ = 0.0;
};

class C3dBlocks final : public FrameBlocks {
 public:
  C3dBlocks(const std::filesystem::path& path, std::size_t frames_per_block)
      : file_(path.string()), reader_(path), per_block_(std::max<std::size_t>(1, frames_per_block)) {
    const io::C3dFile& h = reader_.header();
    try {
      RequireC3dRate(h);
    } catch (const InputError& e) {
      throw InputError::InFile(file_, e.what());
    }
    sensors_ = FromPoints(h.point_labels, {}, Eigen::MatrixXd(0, 3 * h.point_labels.size()), "C3D");
    for (const auto& e : h.events) sensors_.events.push_back({e.context, e.label, e.time_s});
    Rewind();
  }
  const Measurements& sensors() const override { return sensors_; }
  void Rewind() override {
    reader_.Rewind();
    drop_.Reset(sensors_.num_sensors());
    frames_ = 0;
    previous_t_ = 0.0;
  }
  bool Next(Measurements& block) override {
    if (!reader_.Next(rows_, per_block_)) {
      // LoadLabData's checks of the whole file, in its order.
      if (frames_ == 0) throw InputError::InFile(file_, "the file holds no frames");
      if (sensors_.num_sensors() == 0) throw InputError::InFile(file_, "the file holds no sensors (no labels)");
      return false;
    }
    const std::size_t n = static_cast<std::size_t>(rows_.points_m.rows());
    try {
      time_s_ = C3dTimes(reader_.header(), frames_, n, std::move(time_s_));
      block = FromPoints(sensors_.sensor_names, time_s_, rows_.points_m, "C3D", frames_, previous_t_);
    } catch (const InputError& e) {
      throw InputError::InFile(file_, e.what());
    }
    InvalidByResidual(rows_.residuals, block);
    drop_.Drop(block);
    frames_ += block.num_frames();
    previous_t_ = block.time_s.back();
    return true;
  }
  std::vector<std::string> Warnings() const override {
    std::vector<std::string> out;
    for (const auto& w : reader_.header().warnings) out.push_back(file_ + ": warning: " + w);
    for (const auto& w : drop_.Warnings(sensors_.sensor_names)) out.push_back(file_ + ": warning: " + w);
    return out;
  }

 private:
  std::string file_;
  io::C3dReader reader_;
  std::size_t per_block_;
  Measurements sensors_;
  io::C3dFile rows_;
  std::vector<double> time_s_;
  ImplausibleSamples drop_;
  std::size_t frames_ = 0;
  double previous_t_ = 0.0;
};

}  // namespace

std::unique_ptr<FrameBlocks> OpenTrcBlocks(const std::filesystem::path& path, std::size_t frames_per_block) {
  return std::make_unique<TrcBlocks>(path, frames_per_block);
}

std::unique_ptr<FrameBlocks> OpenC3dBlocks(const std::filesystem::path& path, std::size_t frames_per_block) {
  return std::make_unique<C3dBlocks>(path, frames_per_block);
}

std::unique_ptr<FrameBlocks> OpenLabFileBlocks(const std::filesystem::path& path, std::size_t frames_per_block) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".trc") return OpenTrcBlocks(path, frames_per_block);
  if (ext == ".c3d") return OpenC3dBlocks(path, frames_per_block);
  return nullptr;
}

// --- Back to lab files ---------------------------------------------------------------

std::vector<std::size_t> EveryNthFrame(std::size_t num_frames, int n) {
  if (n < 1) throw InputError(fmt::format("--every must be a whole number >= 1, got {}", n));
  std::vector<std::size_t> out;
  for (std::size_t f = 0; f < num_frames; f += static_cast<std::size_t>(n)) out.push_back(f);
  if (num_frames > 0 && out.back() != num_frames - 1) out.push_back(num_frames - 1);
  return out;
}

Measurements SelectFrames(const Measurements& m, const std::vector<std::size_t>& frames) {
  Measurements out;
  out.sensor_names = m.sensor_names;
  out.kinds = m.kinds;
  out.events = m.events;
  out.samples.reserve(frames.size() * m.num_sensors());
  for (std::size_t f : frames) {
    out.time_s.push_back(m.time_s.at(f));
    for (std::size_t s = 0; s < m.num_sensors(); ++s) out.samples.push_back(m.at(f, s));
  }
  return out;
}

io::MarkerTable MarkerTableFromC3d(const io::C3dFile& file) {
  io::MarkerTable t;
  t.data_rate_hz = t.camera_rate_hz = t.orig_data_rate_hz = file.point_rate_hz;
  t.units = "m";
  t.marker_names = file.point_labels;
  t.time_s = C3dTimes(file);
  for (int i = 0; i < file.num_frames(); ++i) t.frame_numbers.push_back(file.first_frame + i);
  t.xyz_m = file.points_m;
  return t;
}

io::MarkerTable SelectFrames(const io::MarkerTable& table, const std::vector<std::size_t>& frames) {
  io::MarkerTable out = table;
  out.time_s.clear();
  out.frame_numbers.clear();
  out.warnings.clear();
  out.xyz_m.resize(static_cast<Eigen::Index>(frames.size()), table.xyz_m.cols());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    out.time_s.push_back(table.time_s.at(frames[i]));
    if (!table.frame_numbers.empty()) out.frame_numbers.push_back(table.frame_numbers.at(frames[i]));
    out.xyz_m.row(static_cast<Eigen::Index>(i)) = table.xyz_m.row(static_cast<Eigen::Index>(frames[i]));
  }
  return out;
}

namespace {

std::vector<std::size_t> SensorsMeasuring(const Measurements& m, bool position) {
  std::vector<std::size_t> out;
  for (std::size_t s = 0; s < m.num_sensors(); ++s) {
    if (position ? MeasuresPosition(m.kinds[s]) : MeasuresOrientation(m.kinds[s])) out.push_back(s);
  }
  return out;
}

Eigen::MatrixXd Positions(const Measurements& m, const std::vector<std::size_t>& sensors) {
  Eigen::MatrixXd xyz(static_cast<Eigen::Index>(m.num_frames()), static_cast<Eigen::Index>(3 * sensors.size()));
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t k = 0; k < sensors.size(); ++k) {
      const Sample& s = m.at(f, sensors[k]);
      const Vec3 p = s.valid() ? s.p_world : Vec3::Constant(kNaN);
      xyz.block<1, 3>(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(3 * k)) = p.transpose();
    }
  }
  return xyz;
}

std::vector<std::string> Names(const Measurements& m, const std::vector<std::size_t>& sensors) {
  std::vector<std::string> out;
  for (std::size_t s : sensors) out.push_back(m.sensor_names[s]);
  return out;
}

}  // namespace

io::MarkerTable MarkerTableFromMeasurements(const Measurements& m, double rate_hz) {
  const auto sensors = SensorsMeasuring(m, true);
  if (sensors.empty()) throw InputError("the measurements hold no position (or combined) sensors: nothing to write as markers");
  io::MarkerTable t;
  t.data_rate_hz = t.camera_rate_hz = t.orig_data_rate_hz = RateOr(rate_hz, m, "a TRC file");
  t.units = "m";
  t.marker_names = Names(m, sensors);
  t.time_s = m.time_s;
  t.xyz_m = Positions(m, sensors);
  return t;
}

io::C3dFile C3dFromMeasurements(const Measurements& m, double rate_hz, std::vector<std::string>* warnings) {
  const auto sensors = SensorsMeasuring(m, true);
  if (sensors.empty()) throw InputError("the measurements hold no position (or combined) sensors: nothing to write as C3D points");
  if (m.num_frames() == 0) throw InputError("the measurements hold no frames");
  io::C3dFile c;
  c.point_rate_hz = RateOr(rate_hz, m, "a C3D file");
  // C3D stores a rate and a first frame number, not times. Text files round their times
  // (TRC often to 1 ms, 6 % of a frame at 60 Hz): a tenth of a frame is tolerated.
  const double dt = 1.0 / c.point_rate_hz, t0 = m.time_s.front();
  double largest_shift_s = 0.0;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    const double expected = t0 + static_cast<double>(f) * dt;
    if (std::abs(m.time_s[f] - expected) > 0.1 * dt) {
      throw InputError(fmt::format("C3D holds evenly spaced frames at one rate, but frame {} is at {} s, not {} s "
                                   "({} Hz from frame 1 at {} s)",
                                   f + 1, m.time_s[f], expected, c.point_rate_hz, t0));
    }
    largest_shift_s = std::max(largest_shift_s, std::abs(m.time_s[f] - expected));
  }
  if (largest_shift_s > 1e-6 && warnings) {
    warnings->push_back(fmt::format("frame times moved onto the C3D's {} Hz clock by up to {:.3g} ms", c.point_rate_hz,
                                    largest_shift_s * 1e3));
  }
  const double first = t0 * c.point_rate_hz;
  double shift_s = 0.0;  // added to every time (events too) when the start is moved to frame 1
  if (first >= -1e-3 && std::abs(first - std::round(first)) < 1e-3 && first < 2e9) {
    c.first_frame = static_cast<int>(std::lround(first)) + 1;
  } else {
    c.first_frame = 1;
    shift_s = -t0;
    if (warnings) {
      warnings->push_back(fmt::format("the first frame at {} s is not a whole frame number at {} Hz: the C3D starts at "
                                      "frame 1 (times shifted by {} s)",
                                      t0, c.point_rate_hz, -t0));
    }
  }
  c.point_scale = -0.1;
  c.point_units = "mm";
  c.point_labels = Names(m, sensors);
  c.points_m = Positions(m, sensors);
  c.residuals = Eigen::MatrixXd::Zero(c.points_m.rows(), static_cast<Eigen::Index>(sensors.size()));
  c.camera_masks = Eigen::MatrixXi::Zero(c.points_m.rows(), static_cast<Eigen::Index>(sensors.size()));
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t k = 0; k < sensors.size(); ++k) {
      if (!m.at(f, sensors[k]).valid()) c.residuals(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) = -1.0;
    }
  }
  // Event times are on the same clock as frame i at (first_frame - 1 + i) / rate.
  for (const auto& e : m.events) c.events.push_back({e.context, e.label, e.time_s + shift_s});
  return c;
}

io::OrientationTable OrientationTableFromMeasurements(const Measurements& m, double rate_hz, const Mat3& R_file_world,
                                                      std::vector<std::string>* warnings) {
  const auto sensors = SensorsMeasuring(m, false);
  if (sensors.empty()) {
    throw InputError("the measurements hold no orientation (or combined) sensors: nothing to write as OpenSense quaternions");
  }
  io::OrientationTable t;
  t.rate_hz = RateOr(rate_hz, m, "an OpenSense file");
  t.labels = Names(m, sensors);
  t.time_s = m.time_s;
  t.q.reserve(m.num_frames() * sensors.size());
  std::vector<Mat3> last(sensors.size(), Mat3::Identity());
  std::size_t held = 0;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t k = 0; k < sensors.size(); ++k) {
      const Sample& s = m.at(f, sensors[k]);
      if (s.valid()) last[k] = R_file_world * s.R_world;
      else ++held;
      t.q.push_back(QuatFromMatrix(last[k]));
    }
  }
  if (held > 0 && warnings) {
    warnings->push_back(fmt::format("{} missing orientation samples written as the sensor's last valid orientation "
                                    "(identity before the first): OpenSense files have no gaps",
                                    held));
  }
  return t;
}

namespace {

io::GrfPoint ParseGrfPoint(const std::string& text) {
  if (text == "origin") return io::GrfPoint::kPlateCentre;
  if (text == "cop") return io::GrfPoint::kCentreOfPressure;
  throw InputError("--grf-point must be origin (the plate centre) or cop (the centre of pressure), got '" + text + "'");
}

io::C3dFile ReadC3dForConvert(const std::filesystem::path& in, ConvertSummary& s) {
  io::C3dFile c3d = io::ReadC3d(in);
  for (const auto& w : c3d.warnings) s.warnings.push_back(in.string() + ": warning: " + w);
  s.from = LabFormat::kC3d;
  s.frames_in = s.frames_out = static_cast<std::size_t>(c3d.num_frames());
  return c3d;
}

// The C3D's points as a TRC (every Nth frame), frame numbers kept as OpenSim does.
std::string C3dTrcText(const std::filesystem::path& in, const io::C3dFile& c3d, const ConvertOptions& options,
                       const std::string& file_name, ConvertSummary& s) {
  io::MarkerTable table;
  try {
    table = MarkerTableFromC3d(c3d);
  } catch (const InputError& e) {
    throw InputError::InFile(in.string(), e.what());
  }
  if (table.marker_names.empty()) {
    throw InputError::InFile(in.string(), "the file holds no points (markers) for a .trc; its analog channels "
                                          "convert to .sto");
  }
  table = SelectFrames(table, EveryNthFrame(table.time_s.size(), options.every));
  table.data_rate_hz /= options.every;
  s.frames_out = table.time_s.size();
  s.sensors_out = table.marker_names.size();
  return io::FormatTrc(table, options.trc_units, file_name);
}

std::size_t PlateCount(const std::filesystem::path& in, const io::C3dFile& c3d) {
  try {
    return io::ReadForcePlates(c3d).size();
  } catch (const InputError& e) {
    throw InputError::InFile(in.string(), e.what());
  }
}

// The body each plate's force is applied to: --loads-body PLATE=BODY, else the foot the
// markers put on it (io::FeetOnPlates), else a placeholder (noted).
std::vector<std::string> LoadsBodies(const io::C3dFile& c3d, const ConvertOptions& options, ConvertSummary& s) {
  const std::vector<io::ForcePlate> plates = io::ReadForcePlates(c3d);
  std::vector<std::string> given(plates.size());
  for (const std::string& spec : options.loads_bodies) {
    const auto eq = spec.find('=');
    const auto plate = eq == std::string::npos ? std::nullopt : ParseDouble(spec.substr(0, eq));
    if (!plate || *plate != std::floor(*plate) || *plate < 1 || *plate > static_cast<double>(plates.size()) || eq + 1 == spec.size()) {
      throw InputError(fmt::format("--loads-body '{}': expected PLATE=BODY with PLATE from 1 to {} (the file's force plates), e.g. 1=calcn_r",
                                   spec, plates.size()));
    }
    given[static_cast<std::size_t>(*plate) - 1] = spec.substr(eq + 1);
  }
  const io::PlateFeet feet = io::FeetOnPlates(c3d, plates);
  std::vector<std::string> bodies(plates.size());
  for (std::size_t i = 0; i < plates.size(); ++i) {
    if (!given[i].empty()) {
      bodies[i] = given[i];
      s.notes.push_back(fmt::format("ExternalLoads: plate {} on {} (--loads-body)", i + 1, given[i]));
      continue;
    }
    bodies[i] = feet.body[i];
    s.notes.push_back("ExternalLoads: " + feet.notes[i] + (feet.body[i].empty() ? fmt::format("; applied_to_body is a placeholder: give --loads-body {}=BODY", i + 1) : ""));
  }
  return bodies;
}

// Analog (.sto) or GRF (.mot) of a C3D, every sample: OpenSim reads them at the analog rate.
std::string C3dChannelsText(const std::filesystem::path& in, const io::C3dFile& c3d, bool grf,
                            const ConvertOptions& options, ConvertSummary& s) {
  try {
    return io::FormatSto(grf ? io::GrfTable(c3d, ParseGrfPoint(options.grf_point), &s.warnings) : io::AnalogTable(c3d));
  } catch (const InputError& e) {
    throw InputError::InFile(in.string(), e.what());
  }
}

ConvertSummary ConvertC3dToOpenSim(const std::filesystem::path& in, const std::filesystem::path& dir,
                                   const ConvertOptions& options) {
  ConvertSummary s;
  s.to = "opensim";
  if (Lower(in.extension().string()) != ".c3d") {
    throw InputError("convert --to opensim: the input '" + in.string() + "' is not a .c3d file");
  }
  if (std::filesystem::exists(dir) && !std::filesystem::is_directory(dir)) {
    throw InputError("convert --to opensim: the output '" + dir.string() + "' exists and is not a directory");
  }
  ParseGrfPoint(options.grf_point);
  const io::C3dFile c3d = ReadC3dForConvert(in, s);
  const std::string stem = in.stem().string();
  // Everything is formatted before anything is written.
  std::vector<std::pair<std::filesystem::path, std::string>> files;
  if (c3d.num_points() > 0) files.emplace_back(dir / (stem + ".trc"), C3dTrcText(in, c3d, options, stem + ".trc", s));
  if (const std::size_t plates = PlateCount(in, c3d); plates > 0) {
    files.emplace_back(dir / (stem + "_grf.mot"), C3dChannelsText(in, c3d, true, options, s));
    files.emplace_back(dir / (stem + "_grf.xml"), io::FormatExternalLoads(stem + "_grf", LoadsBodies(c3d, options, s), stem + "_grf.mot"));
  }
  if (c3d.analog.cols() > 0) files.emplace_back(dir / (stem + "_analog.sto"), C3dChannelsText(in, c3d, false, options, s));
  files.emplace_back(dir / (stem + "_events.csv"), io::FormatEventsCsv(c3d));
  if (files.size() == 1) {
    throw InputError::InFile(in.string(), "the file holds no points, analog channels or force plates to convert");
  }
  for (const auto& [path, text] : files) {
    WriteFileAtomic(path, text);
    s.written.push_back(path);
  }
  return s;
}

}  // namespace

ConvertSummary ConvertLabFile(const std::filesystem::path& in, const std::filesystem::path& out,
                              const ConvertOptions& options) {
  if (options.every < 1) throw InputError(fmt::format("--every must be a whole number >= 1, got {}", options.every));
  const bool cropped = !options.time_range_s.empty();
  if (cropped && options.time_range_s.size() != 2) throw InputError("--time-range takes two times in seconds, T0 T1");
  if (cropped && options.to == "opensim") {
    throw InputError("--time-range is for measurement outputs (.trc, .c3d, .tsv, .sto), not --to opensim");
  }
  if (options.to == "opensim") return ConvertC3dToOpenSim(in, out, options);
  if (!options.to.empty()) throw InputError("--to must be opensim (or left out: by the extension), got '" + options.to + "'");
  ConvertSummary s;
  const std::string ext = Lower(out.extension().string());
  s.to = ext.empty() ? "" : ext.substr(1);
  const bool from_c3d = Lower(in.extension().string()) == ".c3d" && !std::filesystem::is_directory(in);
  const bool c3d_channels = from_c3d && (s.to == "sto" || s.to == "mot") && options.map.empty();
  const std::vector<std::string> outputs = {"trc", "c3d", "tsv", "sto"};
  if (!c3d_channels && std::find(outputs.begin(), outputs.end(), s.to) == outputs.end()) {
    throw InputError("convert: cannot write '" + out.string() + "': " +
                     (s.to == "mot" ? "joint angles (.mot) come from 'kinefit ik'; "
                                    : "unknown output format '" + ext + "'; ") +
                     "convert writes .trc (markers), .c3d (points), .tsv (kinefit measurements) or .sto (OpenSense "
                     "quaternions; from a C3D: its analog channels), .mot from a C3D (ground reaction forces), or "
                     "--to opensim DIR");
  }
  if (std::filesystem::is_directory(out)) throw InputError("convert: the output '" + out.string() + "' is a directory");
  std::error_code ec;
  if (std::filesystem::exists(out) && std::filesystem::equivalent(in, out, ec)) {
    throw InputError("convert: the output '" + out.string() + "' is the input file");
  }
  if (s.to == "trc" && !(io::MetresPerUnit(options.trc_units) > 0.0)) {
    throw InputError("--units must be mm, cm or m, got '" + options.trc_units + "'");
  }

  // C3D → .sto (analog channels) or .mot (ground reaction forces).
  if (c3d_channels && cropped) throw InputError("--time-range is for markers and sensors, not a C3D's analog or GRF outputs");
  if (c3d_channels) {
    const io::C3dFile c3d = ReadC3dForConvert(in, s);
    const std::string text = C3dChannelsText(in, c3d, s.to == "mot", options, s);
    s.sensors_out = s.to == "mot" ? PlateCount(in, c3d) : static_cast<std::size_t>(c3d.analog.cols());
    WriteFileAtomic(out, text);
    s.written.push_back(out);
    return s;
  }
  // C3D → TRC without a map copies every point with its frame numbers, as OpenSim does.
  if (from_c3d && s.to == "trc" && options.map.empty() && !cropped) {
    const io::C3dFile c3d = ReadC3dForConvert(in, s);
    WriteFileAtomic(out, C3dTrcText(in, c3d, options, out.filename().string(), s));
    s.written.push_back(out);
    return s;
  }
  // C3D → C3D as it is: analogs, force-plate parameters and events stay.
  if (from_c3d && s.to == "c3d" && options.map.empty() && options.every == 1 && !cropped) {
    const io::C3dFile c3d = ReadC3dForConvert(in, s);
    s.sensors_out = static_cast<std::size_t>(c3d.num_points());
    io::WriteC3d(out, c3d);
    s.written.push_back(out);
    return s;
  }

  LabData d = LoadLabData(in);
  s.from = d.format;
  s.warnings = d.warnings;
  s.frames_in = d.measurements.num_frames();
  Measurements m = std::move(d.measurements);
  if (!options.map.empty()) m = ApplySensorMap(LoadSensorMap(options.map), m, nullptr, &s.warnings);
  if (cropped) m = CropToTimeRange(m, options.time_range_s[0], options.time_range_s[1]);
  // C3D cannot hold the extra last frame EveryNthFrame keeps: it would break the rate.
  std::vector<std::size_t> frames = EveryNthFrame(m.num_frames(), options.every);
  if (s.to == "c3d" && frames.size() > 1 && (m.num_frames() - 1) % static_cast<std::size_t>(options.every) != 0) {
    frames.pop_back();
  }
  m = SelectFrames(m, frames);
  const double rate_hz = d.rate_hz > 0.0 ? d.rate_hz / options.every : 0.0;
  s.frames_out = m.num_frames();

  std::vector<std::string> dropped;
  const bool wants_position = s.to != "sto";
  for (std::size_t k = 0; k < m.num_sensors(); ++k) {
    const bool written = wants_position ? MeasuresPosition(m.kinds[k]) : MeasuresOrientation(m.kinds[k]);
    if (s.to != "tsv" && (!written || m.kinds[k] == SensorKind::kCombined)) dropped.push_back(m.sensor_names[k]);
    if (s.to == "tsv" || written) ++s.sensors_out;
  }
  if (!dropped.empty() && s.sensors_out > 0) {
    s.warnings.push_back(fmt::format("{} holds {} only: {} of {} sensors {} ({})", s.to,
                                     wants_position ? "positions" : "orientations", dropped.size(), m.num_sensors(),
                                     wants_position ? "lose their orientation or are left out"
                                                    : "lose their position or are left out",
                                     Join(dropped)));
  }
  if (s.to == "tsv") {
    std::set<std::string_view> seen;
    for (const std::string& name : m.sensor_names) {
      if (name.empty() || std::any_of(name.begin(), name.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); })) {
        throw InputError(fmt::format("convert: sensor '{}' of {}: a measurements.tsv name cannot be empty or hold spaces; "
                                     "rename it with a sensor map (--map)",
                                     name, in.string()));
      }
      if (!seen.insert(name).second) {
        throw InputError(fmt::format("convert: label '{}' appears more than once in {}; a measurements.tsv names each "
                                     "sensor once: select one with a sensor map (--map)",
                                     name, in.string()));
      }
    }
    WriteMeasurements(out, m);
  } else if (s.to == "trc") {
    io::WriteTrc(out, MarkerTableFromMeasurements(m, rate_hz), options.trc_units);
  } else if (s.to == "c3d") {
    io::WriteC3d(out, C3dFromMeasurements(m, rate_hz, &s.warnings));
  } else {
    io::WriteOpenSenseQuaternions(out, OrientationTableFromMeasurements(m, rate_hz, Mat3::Identity(), &s.warnings));
  }
  return s;
}

}  // namespace kinefit
