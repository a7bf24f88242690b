// C3D writer: Intel (little-endian IEEE), float storage. Kept apart from the reader so
// each stays readable.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/io/c3d.h"
#include "kinefit/io/lines.h"
#include "kinefit/io/trc.h"

namespace kinefit::io {

namespace {

constexpr std::size_t kBlock = 512;
// Parameter offsets are int16: keep every entry well below 32767 bytes.
constexpr std::size_t kMaxEntryBytes = 32000;
constexpr std::size_t kMaxPerParameter = 255;  // dimensions are single bytes

void PutU16(std::string& out, std::size_t pos, unsigned v) {
  out[pos] = static_cast<char>(v & 0xFF);
  out[pos + 1] = static_cast<char>((v >> 8) & 0xFF);
}
void PutF32(std::string& out, std::size_t pos, double v) {
  const uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(v));
  for (int k = 0; k < 4; ++k) out[pos + k] = static_cast<char>((bits >> (8 * k)) & 0xFF);
}
void AppendI16(std::string& out, int v) {
  const auto u = static_cast<uint16_t>(static_cast<int16_t>(v));
  out += static_cast<char>(u & 0xFF);
  out += static_cast<char>(u >> 8);
}
void AppendF32(std::string& out, double v) {
  const uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(v));
  for (int k = 0; k < 4; ++k) out += static_cast<char>((bits >> (8 * k)) & 0xFF);
}

// int16 parameter words holding unsigned quantities wrap to negative above 32767, as
// every reader expects.
int AsInt16Word(int64_t v) { return static_cast<int>(static_cast<int16_t>(static_cast<uint16_t>(v & 0xFFFF))); }

class ParameterSection {
 public:
  void Group(int id, const std::string& name, const std::string& description) {
    std::string rest;
    AppendText(rest, description);
    Add(-id, name, rest);
  }
  // A char array [max length, count], split into NAME, NAME2, ... of at most 255 strings.
  void Strings(int id, const std::string& name, const std::vector<std::string>& values) {
    std::size_t length = 1;
    for (const auto& v : values) length = std::max(length, v.size());
    if (length > 255) {
      throw InputError(fmt::format("C3D writer: {} holds a string of {} characters; at most 255 fit", name, length));
    }
    const std::size_t per = std::min(kMaxPerParameter, kMaxEntryBytes / length);
    std::size_t chunk = 0;
    for (std::size_t first = 0; first < values.size() || (first == 0 && values.empty()); first += per, ++chunk) {
      const std::size_t n = std::min(per, values.size() - first);
      std::string rest;
      rest += static_cast<char>(-1);
      rest += static_cast<char>(2);
      rest += static_cast<char>(length);
      rest += static_cast<char>(n);
      for (std::size_t i = first; i < first + n; ++i) rest += values[i] + std::string(length - values[i].size(), ' ');
      AppendText(rest, "");
      Add(id, chunk == 0 ? name : fmt::format("{}{}", name, chunk + 1), rest);
      if (values.empty()) break;
    }
  }
  void String(int id, const std::string& name, const std::string& value) {
    std::string rest;
    rest += static_cast<char>(-1);
    rest += static_cast<char>(1);
    rest += static_cast<char>(value.size());
    rest += value;
    AppendText(rest, "");
    Add(id, name, rest);
  }
  void Int16(int id, const std::string& name, const std::vector<int>& values, bool scalar) {
    std::string rest;
    rest += static_cast<char>(2);
    AppendDims(rest, values.size(), scalar);
    for (int v : values) AppendI16(rest, v);
    AppendText(rest, "");
    Add(id, name, rest);
  }
  void Float(int id, const std::string& name, const std::vector<double>& values, bool scalar) {
    std::string rest;
    rest += static_cast<char>(4);
    AppendDims(rest, values.size(), scalar);
    for (double v : values) AppendF32(rest, v);
    AppendText(rest, "");
    Add(id, name, rest);
  }
  // Float arrays beyond 255 values continue in NAME2, NAME3, ...
  void Floats(int id, const std::string& name, const std::vector<double>& values) {
    std::size_t chunk = 0;
    for (std::size_t first = 0; first < values.size() || (first == 0 && values.empty()); first += kMaxPerParameter) {
      const std::size_t n = std::min(kMaxPerParameter, values.size() - first);
      Float(id, chunk == 0 ? name : fmt::format("{}{}", name, chunk + 1),
            std::vector<double>(values.begin() + static_cast<std::ptrdiff_t>(first),
                                values.begin() + static_cast<std::ptrdiff_t>(first + n)),
            false);
      ++chunk;
      if (values.empty()) break;
    }
  }
  void Int16s(int id, const std::string& name, const std::vector<int>& values) {
    std::size_t chunk = 0;
    for (std::size_t first = 0; first < values.size() || (first == 0 && values.empty()); first += kMaxPerParameter) {
      const std::size_t n = std::min(kMaxPerParameter, values.size() - first);
      Int16(id, chunk == 0 ? name : fmt::format("{}{}", name, chunk + 1),
            std::vector<int>(values.begin() + static_cast<std::ptrdiff_t>(first),
                             values.begin() + static_cast<std::ptrdiff_t>(first + n)),
            false);
      ++chunk;
      if (values.empty()) break;
    }
  }
  // A [2, n] float array (EVENT:TIMES).
  void FloatPairs(int id, const std::string& name, const std::vector<double>& values) {
    std::string rest;
    rest += static_cast<char>(4);
    rest += static_cast<char>(2);
    rest += static_cast<char>(2);
    rest += static_cast<char>(values.size() / 2);
    for (double v : values) AppendF32(rest, v);
    AppendText(rest, "");
    Add(id, name, rest);
  }

  // A parameter as read (any type and dimensions). Char arrays are rebuilt from their
  // trimmed strings, padded to dims[0].
  void Copy(int id, const C3dParameter& p) {
    if (p.dims.size() > 7) throw InputError(fmt::format("C3D writer: {}:{} has {} dimensions", p.group, p.name, p.dims.size()));
    std::string rest;
    rest += static_cast<char>(static_cast<int8_t>(p.type));
    rest += static_cast<char>(p.dims.size());
    std::size_t count = 1;
    for (int d : p.dims) {
      if (d < 0 || d > 255) throw InputError(fmt::format("C3D writer: {}:{} has a dimension of {}", p.group, p.name, d));
      rest += static_cast<char>(d);
      count *= static_cast<std::size_t>(d);
      if (count > kMaxEntryBytes) break;  // Add() refuses it
    }
    if (p.type == -1) {
      const std::size_t length = p.dims.empty() ? 1 : static_cast<std::size_t>(p.dims[0]);
      const std::size_t strings = length == 0 ? 0 : std::min(count, kMaxEntryBytes) / length;
      for (std::size_t i = 0; i < strings; ++i) {
        const std::string v = i < p.strings.size() ? p.strings[i].substr(0, length) : std::string();
        rest += v + std::string(length - v.size(), ' ');
      }
    } else {
      for (std::size_t i = 0; i < std::min(count, kMaxEntryBytes); ++i) {
        const double v = i < p.numbers.size() ? p.numbers[i] : 0.0;
        if (p.type == 1) rest += static_cast<char>(static_cast<int8_t>(std::clamp(v, -128.0, 127.0)));
        if (p.type == 2) AppendI16(rest, static_cast<int>(std::clamp(v, -32768.0, 32767.0)));
        if (p.type == 4) AppendF32(rest, v);
      }
    }
    AppendText(rest, p.description);
    Add(id, p.name, rest);
  }

  // The section: its 4-byte header, the entries chained by offsets, a terminator,
  // padded to whole blocks.
  std::string Serialize() const {
    std::string body;
    for (const auto& e : entries_) body += e;
    body += std::string(2, '\0');  // name length 0: end of the chain
    const std::size_t blocks = (4 + body.size() + kBlock - 1) / kBlock;
    if (blocks > 255) {
      throw InputError(fmt::format("C3D writer: the parameters need {} blocks; at most 255 fit", blocks));
    }
    std::string out;
    out += static_cast<char>(1);
    out += static_cast<char>(0x50);
    out += static_cast<char>(blocks);
    out += static_cast<char>(84);  // Intel
    out += body;
    out.resize(blocks * kBlock, '\0');
    return out;
  }

 private:
  static void AppendText(std::string& rest, const std::string& text) {
    rest += static_cast<char>(std::min<std::size_t>(text.size(), 255));
    rest += text.substr(0, 255);
  }
  static void AppendDims(std::string& rest, std::size_t n, bool scalar) {
    if (scalar) {
      rest += static_cast<char>(0);
    } else {
      rest += static_cast<char>(1);
      rest += static_cast<char>(n);
    }
  }
  void Add(int group_id, const std::string& name, const std::string& rest) {
    if (name.empty() || name.size() > 127) throw InputError("C3D writer: bad parameter name '" + name + "'");
    if (rest.size() + 2 > kMaxEntryBytes + 1024) {
      throw InputError(fmt::format("C3D writer: parameter {} needs {} bytes; too large", name, rest.size()));
    }
    std::string e;
    e += static_cast<char>(name.size());
    e += static_cast<char>(static_cast<int8_t>(group_id));
    e += name;
    AppendI16(e, static_cast<int>(rest.size() + 2));  // offset from this word to the next entry
    e += rest;
    entries_.push_back(std::move(e));
  }

  std::vector<std::string> entries_;
};

void CheckStrings(const std::vector<std::string>& values, std::string_view what) {
  for (const auto& v : values) {
    for (char c : v) {
      if (c == '\0') throw InputError(fmt::format("C3D writer: {} {} contains a NUL byte", what, internal::Quote(v)));
    }
  }
}

// Groups written from the file's fields above; every other group is copied as read.
bool WrittenFromFields(std::string_view group) {
  for (std::string_view g : {"POINT", "ANALOG", "TRIAL", "EVENT", "EVENTS", "MANUFACTURER"}) {
    if (internal::EqualsIgnoreCase(group, g)) return true;
  }
  return false;
}

// FORCE_PLATFORM, SUBJECTS, ... stay as they were, so force plates, subjects and lab
// settings survive a C3D → C3D round trip. Plate geometry is in POINT:UNITS, and the
// points are written in mm: CORNERS and ORIGIN are converted with them. The analog
// samples are written scaled (scale 1, offset 0), so CHANNEL and CAL_MATRIX still apply.
void CopyOtherGroups(ParameterSection& s, const C3dFile& file) {
  const double mpu = MetresPerUnit(file.point_units);
  const double to_mm = mpu > 0 ? mpu / 1e-3 : 1.0;
  std::vector<std::string> groups;
  for (const auto& p : file.parameters) {
    if (WrittenFromFields(p.group)) continue;
    auto it = std::find(groups.begin(), groups.end(), p.group);
    if (it == groups.end()) {
      if (groups.size() >= 120) throw InputError("C3D writer: more than 120 parameter groups to copy");
      groups.push_back(p.group);
      s.Group(static_cast<int>(6 + groups.size() - 1), p.group, "");
      it = groups.end() - 1;
    }
    const int id = static_cast<int>(6 + (it - groups.begin()));
    const bool geometry = internal::EqualsIgnoreCase(p.group, "FORCE_PLATFORM") &&
                          (internal::EqualsIgnoreCase(p.name, "CORNERS") || internal::EqualsIgnoreCase(p.name, "ORIGIN"));
    if (geometry && to_mm != 1.0 && p.type != -1) {
      C3dParameter mm = p;
      mm.type = 4;
      for (double& v : mm.numbers) v *= to_mm;
      s.Copy(id, mm);
    } else {
      s.Copy(id, p);
    }
  }
}

}  // namespace

std::string FormatC3d(const C3dFile& file) {
  const std::size_t n_points = file.point_labels.size();
  const std::size_t n_frames = static_cast<std::size_t>(file.points_m.rows());
  const auto np = static_cast<Eigen::Index>(n_points);
  if (static_cast<std::size_t>(file.points_m.cols()) != 3 * n_points) {
    throw InputError(fmt::format("C3D writer: points_m has {} columns, expected 3 x {} points", file.points_m.cols(),
                                 n_points));
  }
  const bool has_residuals = file.residuals.size() > 0;
  const bool has_masks = file.camera_masks.size() > 0;
  if (has_residuals && (file.residuals.rows() != file.points_m.rows() || file.residuals.cols() != np)) {
    throw InputError(fmt::format("C3D writer: residuals are {}x{}, expected {}x{} (or empty)", file.residuals.rows(),
                                 file.residuals.cols(), n_frames, n_points));
  }
  if (has_masks && (file.camera_masks.rows() != file.points_m.rows() || file.camera_masks.cols() != np)) {
    throw InputError(fmt::format("C3D writer: camera_masks are {}x{}, expected {}x{} (or empty)",
                                 file.camera_masks.rows(), file.camera_masks.cols(), n_frames, n_points));
  }
  if (!file.point_descriptions.empty() && file.point_descriptions.size() != n_points) {
    throw InputError(fmt::format("C3D writer: {} point descriptions for {} points", file.point_descriptions.size(),
                                 n_points));
  }
  if (n_points > 65535) throw InputError(fmt::format("C3D writer: {} points; at most 65535 fit", n_points));
  if (!std::isfinite(file.point_rate_hz) || file.point_rate_hz <= 0) {
    throw InputError(fmt::format("C3D writer: point_rate_hz = {} is not a positive rate", file.point_rate_hz));
  }
  if (n_frames > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    throw InputError("C3D writer: too many frames");
  }
  if (file.first_frame < 1) throw InputError(fmt::format("C3D writer: first_frame = {}; expected >= 1", file.first_frame));

  // Analog channels.
  const std::size_t n_channels = static_cast<std::size_t>(file.analog.cols());
  std::size_t samples_per_frame = 0;
  if (n_channels > 0) {
    const double ratio = file.analog_rate_hz / file.point_rate_hz;
    samples_per_frame = std::isfinite(ratio) && ratio >= 0.5 && ratio < 65536 ? static_cast<std::size_t>(std::llround(ratio)) : 0;
    if (samples_per_frame < 1 || std::abs(ratio - static_cast<double>(samples_per_frame)) > 1e-6 * ratio) {
      throw InputError(fmt::format("C3D writer: analog_rate_hz = {} is not a whole multiple of point_rate_hz = {}",
                                   file.analog_rate_hz, file.point_rate_hz));
    }
    if (static_cast<std::size_t>(file.analog.rows()) != n_frames * samples_per_frame) {
      throw InputError(fmt::format("C3D writer: analog has {} samples, expected {} frames x {} samples per frame",
                                   file.analog.rows(), n_frames, samples_per_frame));
    }
    if (n_channels * samples_per_frame > 65535) {
      throw InputError(fmt::format("C3D writer: {} analog values per frame; at most 65535 fit",
                                   n_channels * samples_per_frame));
    }
  } else if (file.analog.rows() != 0) {
    // Zero channels: nothing to write, whatever the row count.
  }
  auto sized = [](std::vector<std::string> v, std::size_t n, const char* prefix) {
    const bool generate = v.empty();
    v.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (generate || v[i].empty()) v[i] = prefix[0] ? fmt::format("{}{}", prefix, i + 1) : std::string();
    }
    return v;
  };
  const std::vector<std::string> analog_labels = sized(file.analog_labels, n_channels, "ANALOG");
  const std::vector<std::string> analog_units = sized(file.analog_units, n_channels, "");
  const std::vector<std::string> analog_descriptions = sized(file.analog_descriptions, n_channels, "");
  if (!file.analog_labels.empty() && file.analog_labels.size() != n_channels) {
    throw InputError(fmt::format("C3D writer: {} analog labels for {} channels", file.analog_labels.size(), n_channels));
  }
  CheckStrings(file.point_labels, "point label");
  CheckStrings(file.point_descriptions, "point description");
  CheckStrings(analog_labels, "analog label");
  for (const auto& l : file.point_labels) {
    if (l.empty()) throw InputError("C3D writer: empty point label");
  }
  if (file.events.size() > 255) {
    throw InputError(fmt::format("C3D writer: {} events; at most 255 fit in the EVENT group", file.events.size()));
  }

  // Residuals: stored as a byte of |scale| (in mm). Pick a scale that fits the largest.
  double residual_to_mm = 1.0;
  if (const double mpu = MetresPerUnit(file.point_units); mpu > 0) residual_to_mm = mpu / 1e-3;
  double scale = std::isfinite(file.point_scale) && file.point_scale != 0 ? std::abs(file.point_scale) : 0.1;
  if (has_residuals) {
    double max_residual = 0;
    for (Eigen::Index i = 0; i < file.residuals.size(); ++i) {
      const double r = file.residuals.data()[i] * residual_to_mm;
      if (std::isfinite(r)) max_residual = std::max(max_residual, r);
    }
    scale = std::max(scale, max_residual / 255.0);
  }

  // Parameters (DATA_START depends on their size; build once to measure).
  const int64_t last_frame = static_cast<int64_t>(file.first_frame) + static_cast<int64_t>(n_frames) - 1;
  auto parameters = [&](int data_start) {
    ParameterSection s;
    s.Group(1, "POINT", "3-D point parameters");
    s.Int16(1, "USED", {AsInt16Word(static_cast<int64_t>(n_points))}, true);
    if (n_frames <= 65535) {
      s.Int16(1, "FRAMES", {AsInt16Word(static_cast<int64_t>(n_frames))}, true);
    } else {
      s.Float(1, "FRAMES", {static_cast<double>(n_frames)}, true);  // the common >65535 convention
    }
    s.Int16(1, "DATA_START", {data_start}, true);
    s.Float(1, "SCALE", {-scale}, true);
    s.Float(1, "RATE", {file.point_rate_hz}, true);
    s.String(1, "UNITS", "mm");
    s.Strings(1, "LABELS", file.point_labels);
    s.Strings(1, "DESCRIPTIONS", file.point_descriptions.empty() ? std::vector<std::string>(n_points)
                                                                 : file.point_descriptions);
    s.Group(2, "ANALOG", "Analog data parameters");
    s.Int16(2, "USED", {AsInt16Word(static_cast<int64_t>(n_channels))}, true);
    s.Float(2, "RATE", {file.point_rate_hz * static_cast<double>(samples_per_frame)}, true);
    s.Float(2, "GEN_SCALE", {1.0}, true);
    s.Floats(2, "SCALE", std::vector<double>(n_channels, 1.0));
    s.Int16s(2, "OFFSET", std::vector<int>(n_channels, 0));
    s.Strings(2, "LABELS", analog_labels);
    s.Strings(2, "DESCRIPTIONS", analog_descriptions);
    s.Strings(2, "UNITS", analog_units);
    s.Group(3, "TRIAL", "Trial parameters");
    s.Int16(3, "ACTUAL_START_FIELD",
            {AsInt16Word(file.first_frame), AsInt16Word(static_cast<int64_t>(file.first_frame) >> 16)}, false);
    s.Int16(3, "ACTUAL_END_FIELD", {AsInt16Word(last_frame), AsInt16Word(last_frame >> 16)}, false);
    s.Float(3, "CAMERA_RATE", {file.point_rate_hz}, true);
    if (!file.events.empty()) {
      s.Group(4, "EVENT", "Events");
      std::vector<std::string> contexts, labels;
      std::vector<double> times;
      // By time, as the reader returns them, so rewriting a file is stable.
      std::vector<C3dEvent> events = file.events;
      std::stable_sort(events.begin(), events.end(),
                       [](const C3dEvent& a, const C3dEvent& b) { return a.time_s < b.time_s; });
      for (const auto& e : events) {
        if (!std::isfinite(e.time_s)) throw InputError("C3D writer: event '" + e.label + "' has a non-finite time");
        contexts.push_back(e.context);
        labels.push_back(e.label);
        // [minutes, seconds] keeps float precision for long recordings.
        const double minutes = std::floor(e.time_s / 60.0);
        times.push_back(minutes);
        times.push_back(e.time_s - 60.0 * minutes);
      }
      s.Int16(4, "USED", {static_cast<int>(file.events.size())}, true);
      s.Strings(4, "CONTEXTS", contexts);
      s.Strings(4, "LABELS", labels);
      s.FloatPairs(4, "TIMES", times);
    }
    s.Group(5, "MANUFACTURER", "Software that wrote the file");
    s.String(5, "COMPANY", "kinefit");
    s.String(5, "SOFTWARE", "kinefit");
    CopyOtherGroups(s, file);
    return s.Serialize();
  };
  const std::string measured = parameters(0);
  const int data_start = static_cast<int>(2 + measured.size() / kBlock);  // header, parameters, data
  const std::string params = parameters(data_start);

  std::string out(kBlock, '\0');
  out[0] = 2;  // parameters start in block 2
  out[1] = 0x50;
  PutU16(out, 2, static_cast<unsigned>(n_points));
  PutU16(out, 4, static_cast<unsigned>(n_channels * samples_per_frame));
  PutU16(out, 6, static_cast<unsigned>(std::min<int64_t>(file.first_frame, 65535)));
  PutU16(out, 8, static_cast<unsigned>(std::clamp<int64_t>(last_frame, 0, 65535)));
  PutU16(out, 10, static_cast<unsigned>(std::clamp(file.max_interpolation_gap, 0, 65535)));
  PutF32(out, 12, -scale);
  PutU16(out, 16, static_cast<unsigned>(data_start));
  PutU16(out, 18, static_cast<unsigned>(samples_per_frame));
  PutF32(out, 20, file.point_rate_hz);
  PutU16(out, 298, 12345);  // 4-character event labels (none in the header: see EVENT)
  out += params;

  const double mm_per_metre = 1000.0;
  out.reserve(out.size() + n_frames * (16 * n_points + 4 * n_channels * samples_per_frame) + kBlock);
  const std::size_t frames_to_write = n_points == 0 && samples_per_frame == 0 ? 0 : n_frames;
  for (std::size_t f = 0; f < frames_to_write; ++f) {
    const auto fr = static_cast<Eigen::Index>(f);
    for (Eigen::Index p = 0; p < np; ++p) {
      const double x = file.points_m(fr, 3 * p), y = file.points_m(fr, 3 * p + 1), z = file.points_m(fr, 3 * p + 2);
      if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) {
        for (int k = 0; k < 3; ++k) AppendF32(out, 0.0);
        AppendF32(out, -1.0);
        continue;
      }
      AppendF32(out, x * mm_per_metre);
      AppendF32(out, y * mm_per_metre);
      AppendF32(out, z * mm_per_metre);
      int residual = 0, mask = 0;
      if (has_residuals) {
        const double r = file.residuals(fr, p) * residual_to_mm;
        if (std::isfinite(r) && r > 0) residual = static_cast<int>(std::lround(std::min(r / scale, 255.0)));
      }
      if (has_masks) mask = std::clamp(file.camera_masks(fr, p), 0, 127);
      AppendF32(out, static_cast<double>((mask << 8) | residual));
    }
    for (std::size_t s = 0; s < samples_per_frame; ++s) {
      for (std::size_t c = 0; c < n_channels; ++c) {
        AppendF32(out, file.analog(static_cast<Eigen::Index>(f * samples_per_frame + s), static_cast<Eigen::Index>(c)));
      }
    }
  }
  out.resize((out.size() + kBlock - 1) / kBlock * kBlock, '\0');
  return out;
}

void WriteC3d(const std::filesystem::path& path, const C3dFile& file) { WriteFileAtomic(path, FormatC3d(file)); }

}  // namespace kinefit::io
