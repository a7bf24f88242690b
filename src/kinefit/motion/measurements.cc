#include "kinefit/motion/measurements.h"
#include "kinefit/motion/measurement_blocks.h"

#include <fmt/format.h>

#include <cmath>
#include <map>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/math/so3.h"

namespace kinefit {

int Measurements::FindSensor(std::string_view name) const {
  for (std::size_t i = 0; i < sensor_names.size(); ++i) {
    if (sensor_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double Measurements::rate_hz() const {
  if (time_s.size() < 2) return 0.0;
  return static_cast<double>(time_s.size() - 1) / (time_s.back() - time_s.front());
}

std::filesystem::path MeasurementsPath(const std::filesystem::path& file_or_dir) {
  std::error_code ec;  // a link loop is reported by the reader, naming the file
  if (std::filesystem::is_directory(file_or_dir, ec)) return file_or_dir / "measurements.tsv";
  return file_or_dir;
}

Measurements ReadMeasurements(const std::filesystem::path& path) {
  const std::filesystem::path file = MeasurementsPath(path);
  return ParseMeasurements(ReadFile(file), file.string());
}

namespace {
constexpr const char* kMagic = "kinefit_measurements";
constexpr double kRotationTolerance = 1e-6;
// Numbers a measurement file may hold; anything larger is a unit or format error.
constexpr double kMaxAbsCoordinate = 1e6;
}  // namespace

Measurements ParseMeasurements(std::string_view text, const std::string& file) {
  Measurements m;
  std::map<std::string, int, std::less<>> index;
  int line_no = 0;
  std::size_t pos = 0;
  bool in_header = true, saw_magic = false;
  std::size_t frame_fill = 0;  // sensors seen in the current frame
  std::vector<char> seen;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_no;
    return true;
  };
  auto fail = [&](const std::string& msg) -> InputError { return InputError::AtLine(file, line_no, msg); };

  std::string_view line;
  while (next_line(line)) {
    const std::string_view trimmed = Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    if (in_header) {
      const auto f = SplitAny(trimmed, " \t");
      if (!saw_magic) {
        if (f[0] != kMagic) throw fail(std::string("not a kinefit measurement file: expected '") + kMagic + " 1' on the first line");
        if (f.size() != 2 || f[1] != "1") throw fail("unsupported measurement file version (expected 1)");
        saw_magic = true;
      } else if (f[0] == "sensor") {
        if (f.size() != 3) throw fail("expected 'sensor NAME KIND'");
        const auto kind = ParseSensorKind(f[2]);
        if (!kind) throw fail("unknown sensor kind '" + std::string(f[2]) + "' (expected position, orientation or combined)");
        if (index.count(f[1])) throw fail("sensor '" + std::string(f[1]) + "' is declared twice");
        index.emplace(std::string(f[1]), static_cast<int>(m.sensor_names.size()));
        m.sensor_names.emplace_back(f[1]);
        m.kinds.push_back(*kind);
      } else if (f[0] == "rate_hz" || f[0] == "units") {
        if (f[0] == "units" && (f.size() != 2 || f[1] != "m")) throw fail("units must be 'm' (metres)");
      } else if (f[0] == "endheader") {
        if (m.sensor_names.empty()) throw fail("no sensors declared before endheader");
        in_header = false;
        seen.assign(m.sensor_names.size(), 0);
        // The column line follows.
        if (!next_line(line) || Trim(line).rfind("time", 0) != 0) throw fail("expected the column line 'time\tsensor\tquality ...'");
      } else {
        throw fail("unknown header line '" + std::string(f[0]) + "' (expected sensor, rate_hz, units or endheader)");
      }
      continue;
    }
    const auto f = SplitAny(trimmed, " \t");
    if (f.size() < 3) throw fail("expected at least 'time sensor quality', got " + std::to_string(f.size()) + " fields");
    const auto it = index.find(f[1]);
    if (it == index.end()) {
      const auto close = CloseMatches(f[1], m.sensor_names);
      throw fail("sensor '" + std::string(f[1]) + "' is not declared in the header" +
                 (close.empty() ? "" : "; did you mean " + Join(close, " or ") + "?"));
    }
    const int s = it->second;
    const SensorKind kind = m.kinds[s];
    const std::size_t expected = 3 + (MeasuresPosition(kind) ? 3 : 0) + (MeasuresOrientation(kind) ? 9 : 0);
    if (f.size() != expected) {
      throw fail(fmt::format("sensor '{}' ({}) needs {} fields (time sensor quality{}{}), got {}", f[1], ToString(kind),
                             expected, MeasuresPosition(kind) ? " px py pz" : "",
                             MeasuresOrientation(kind) ? " r11..r33" : "", f.size()));
    }
    double v[15];
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (k == 1) continue;
      const auto d = ParseDouble(f[k]);
      if (!d) throw fail(fmt::format("field {} is not a number: '{}'", k + 1, f[k]));
      if (!std::isfinite(*d)) throw fail(fmt::format("field {} is {}: missing samples are written as quality 0, not NaN", k + 1, f[k]));
      if (std::abs(*d) > kMaxAbsCoordinate) throw fail(fmt::format("field {} = {} is out of range (|x| <= 1e6)", k + 1, f[k]));
      if (k >= 3 && k < 6 && MeasuresPosition(kind) && std::abs(*d) > kMaxAbsPosition_m) {
        throw fail(fmt::format("field {} = {} m is not a position a body can have (|x| <= {:g} m): a unit error?", k + 1,
                               f[k], kMaxAbsPosition_m));
      }
      v[k] = *d;
    }
    const double t = v[0];
    if (frame_fill == 0) {
      if (!m.time_s.empty() && !(t > m.time_s.back())) {
        throw fail(fmt::format("time {} does not increase (previous frame: {})", t, m.time_s.back()));
      }
      m.time_s.push_back(t);
      m.samples.resize(m.samples.size() + m.num_sensors());
      std::fill(seen.begin(), seen.end(), 0);
    } else if (t != m.time_s.back()) {
      throw fail(fmt::format("time {} starts a new frame, but the frame at {} still lacks {} of {} sensors", t,
                             m.time_s.back(), m.num_sensors() - frame_fill, m.num_sensors()));
    }
    if (seen[s]) throw fail("sensor '" + std::string(f[1]) + "' appears twice in the frame at t = " + fmt::format("{}", t));
    seen[s] = 1;
    Sample& sample = m.samples[(m.time_s.size() - 1) * m.num_sensors() + s];
    sample.quality = v[2];
    if (!(sample.quality >= 0.0 && sample.quality <= 1.0)) throw fail(fmt::format("quality {} is outside [0, 1]", v[2]));
    std::size_t k = 3;
    if (MeasuresPosition(kind)) {
      sample.p_world = Vec3(v[3], v[4], v[5]);
      k = 6;
    }
    if (MeasuresOrientation(kind)) {
      Mat3 R;
      R << v[k], v[k + 1], v[k + 2], v[k + 3], v[k + 4], v[k + 5], v[k + 6], v[k + 7], v[k + 8];
      if (sample.valid() && !IsRotation(R, kRotationTolerance)) {
        throw fail("the orientation of sensor '" + std::string(f[1]) + "' is not a rotation matrix (|RᵀR − I| > 1e-6 or det < 0)");
      }
      sample.R_world = sample.valid() ? Orthonormalize(R) : Mat3::Identity();
    }
    frame_fill = (frame_fill + 1) % m.num_sensors();
  }
  if (!saw_magic) throw InputError::InFile(file, std::string("empty file: expected '") + kMagic + " 1'");
  if (in_header) throw InputError::AtLine(file, line_no, "the header has no 'endheader' line");
  if (frame_fill != 0) throw InputError::AtLine(file, line_no, "the last frame is incomplete: every frame lists every sensor");
  if (m.time_s.empty()) throw InputError::AtLine(file, line_no, "the file holds no frames");
  return m;
}

void ImplausibleSamples::Reset(std::size_t num_sensors) {
  dropped_.assign(num_sensors, 0);
  first_t_.assign(num_sensors, 0.0);
}

void ImplausibleSamples::Drop(Measurements& m) {
  for (std::size_t s = 0; s < m.num_sensors(); ++s) {
    for (std::size_t f = 0; f < m.num_frames(); ++f) {
      Sample& x = m.at(f, s);
      if (!x.valid()) continue;
      const bool position_ok = !MeasuresPosition(m.kinds[s]) ||
                               (x.p_world.allFinite() && x.p_world.cwiseAbs().maxCoeff() <= kMaxAbsPosition_m);
      const bool rotation_ok = !MeasuresOrientation(m.kinds[s]) || IsRotation(x.R_world, kRotationTolerance);
      if (position_ok && rotation_ok && std::isfinite(x.quality)) continue;
      if (dropped_[s]++ == 0) first_t_[s] = m.time_s[f];
      x = Sample{0.0, Vec3::Zero(), Mat3::Identity()};
    }
  }
}

std::size_t ImplausibleSamples::total() const {
  std::size_t n = 0;
  for (std::size_t d : dropped_) n += d;
  return n;
}

std::vector<std::string> ImplausibleSamples::Warnings(const std::vector<std::string>& sensor_names) const {
  std::vector<std::string> out;
  for (std::size_t s = 0; s < dropped_.size(); ++s) {
    if (!dropped_[s]) continue;
    out.push_back(fmt::format("sensor '{}': {} sample(s) with a non-finite or absurd value (|x| > {:g} m, or not a "
                              "rotation) treated as missing, the first at t = {:g} s",
                              sensor_names[s], dropped_[s], kMaxAbsPosition_m, first_t_[s]));
  }
  return out;
}

std::size_t DropImplausibleSamples(Measurements& m, std::vector<std::string>* warnings) {
  ImplausibleSamples drop;
  drop.Reset(m.num_sensors());
  drop.Drop(m);
  if (warnings) {
    for (std::string& w : drop.Warnings(m.sensor_names)) warnings->push_back(std::move(w));
  }
  return drop.total();
}

std::string FormatMeasurements(const Measurements& m) {
  std::string out = std::string(kMagic) + " 1\n";
  out += "# kinefit measurements: one row per frame and sensor; quality 0 = missing.\n";
  out += fmt::format("rate_hz {:.10g}\nunits m\n", m.rate_hz());
  for (std::size_t s = 0; s < m.num_sensors(); ++s) out += "sensor " + m.sensor_names[s] + " " + std::string(ToString(m.kinds[s])) + "\n";
  out += "endheader\ntime\tsensor\tquality\tpx\tpy\tpz\tr11\tr12\tr13\tr21\tr22\tr23\tr31\tr32\tr33\n";
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    for (std::size_t s = 0; s < m.num_sensors(); ++s) {
      const Sample& x = m.at(f, s);
      out += fmt::format("{:.10g}\t{}\t{}", m.time_s[f], m.sensor_names[s], x.quality);
      if (MeasuresPosition(m.kinds[s])) out += fmt::format("\t{:.17g}\t{:.17g}\t{:.17g}", x.p_world.x(), x.p_world.y(), x.p_world.z());
      if (MeasuresOrientation(m.kinds[s])) {
        for (int i = 0; i < 9; ++i) out += fmt::format("\t{:.17g}", x.R_world(i / 3, i % 3));
      }
      out += '\n';
    }
  }
  return out;
}

void WriteMeasurements(const std::filesystem::path& path, const Measurements& m) {
  WriteFileAtomic(path, FormatMeasurements(m));
}

}  // namespace kinefit
