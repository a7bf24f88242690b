#include "kinefit/io/trc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/lines.h"
#include "kinefit/io/trc_reader.h"

namespace kinefit::io {

using internal::EqualsIgnoreCase;
using internal::IsBlank;
using internal::Quote;

int MarkerTable::MarkerIndex(std::string_view name) const {
  for (std::size_t i = 0; i < marker_names.size(); ++i) {
    if (marker_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double MetresPerUnit(std::string_view units) {
  units = Trim(units);
  if (EqualsIgnoreCase(units, "mm") || EqualsIgnoreCase(units, "millimeters") ||
      EqualsIgnoreCase(units, "millimetres")) {
    return 1e-3;
  }
  if (EqualsIgnoreCase(units, "cm") || EqualsIgnoreCase(units, "centimeters") ||
      EqualsIgnoreCase(units, "centimetres")) {
    return 1e-2;
  }
  if (EqualsIgnoreCase(units, "m") || EqualsIgnoreCase(units, "meters") || EqualsIgnoreCase(units, "metres")) {
    return 1.0;
  }
  return 0.0;
}

namespace {

// Largest count a header may declare; larger is corrupt, not a big recording.
constexpr int64_t kMaxHeaderCount = std::numeric_limits<int32_t>::max();

// Data rows are tab-separated (empty cells matter) unless the line has no tab at all.
std::vector<std::string_view> SplitRow(std::string_view line) {
  if (line.find('\t') != std::string_view::npos) return SplitEach(line, '\t');
  return SplitAny(line, " ");
}

void DropTrailingBlanks(std::vector<std::string_view>& fields) {
  while (!fields.empty() && Trim(fields.back()).empty()) fields.pop_back();
}

// Appends Unlabeled1, Unlabeled2, ... (the name Vicon and Mokka give unnamed
// trajectories) until there are `count` names.
void NameUnlabeled(std::vector<std::string>& names, std::size_t count) {
  auto k = static_cast<std::size_t>(
      std::count_if(names.begin(), names.end(), [](const std::string& n) { return n.starts_with("Unlabeled"); }));
  while (names.size() < count) names.push_back(fmt::format("Unlabeled{}", ++k));
}

// The most non-blank-terminated cells in any data row from `first` on.
std::size_t WidestRow(const std::vector<std::string_view>& lines, std::size_t first) {
  std::size_t widest = 0;
  for (std::size_t r = first; r < lines.size(); ++r) {
    std::vector<std::string_view> fields = SplitRow(lines[r]);
    DropTrailingBlanks(fields);
    widest = std::max(widest, fields.size());
  }
  return widest;
}

bool LooksNumeric(std::string_view line) {
  const std::vector<std::string_view> tokens = SplitAny(line, " \t");
  return !tokens.empty() && ParseDouble(tokens.front()).has_value();
}

}  // namespace

namespace {

// What the header says that the rows and the closing warnings need.
struct TrcHeader {
  std::size_t data_index = 0;  // the first line that may be a data row
  std::optional<int64_t> frames, markers;
  double scale = 1.0;  // metres per unit
};

// The header lines of `lines` (from the first non-blank one to the optional X1 Y1 Z1 line)
// into `table`: rates, units, marker names, header warnings. `lines` needs at least the
// five lines after any leading blank ones (fewer only when the file has no more).
TrcHeader ParseTrcHeader(const std::vector<std::string_view>& lines, const std::string& file, MarkerTable& table) {
  auto line_no = [](std::size_t index) { return static_cast<int64_t>(index + 1); };
  TrcHeader h;
  std::size_t i = 0;
  while (i < lines.size() && IsBlank(lines[i])) ++i;
  if (i == lines.size()) {
    throw InputError::AtLine(file, 1, "empty file; expected a TRC file starting with 'PathFileType'");
  }
  {
    const std::vector<std::string_view> tokens = SplitAny(lines[i], " \t");
    if (!EqualsIgnoreCase(tokens.front(), "PathFileType")) {
      throw InputError::AtLine(file, line_no(i),
                               "expected a TRC header line starting with 'PathFileType', got " +
                                   Quote(tokens.front()));
    }
  }
  const std::size_t key_index = i + 1, value_index = i + 2, names_index = i + 3;
  if (names_index >= lines.size()) {
    throw InputError::AtLine(file, line_no(std::min(names_index, lines.size())),
                             "truncated header: expected a line of header keys (DataRate CameraRate ...), "
                             "a line of their values and the 'Frame# Time <markers>' line");
  }

  // Header keys and values, matched by position.
  const std::vector<std::string_view> keys = SplitAny(lines[key_index], " \t");
  const std::vector<std::string_view> values = SplitAny(lines[value_index], " \t");
  if (keys.size() != values.size()) {
    table.warnings.push_back(fmt::format("line {}: {} header keys but {} values on line {}", line_no(key_index),
                                         keys.size(), values.size(), line_no(value_index)));
  }
  auto value_of = [&](std::string_view key) -> std::optional<std::string_view> {
    for (std::size_t k = 0; k < keys.size() && k < values.size(); ++k) {
      if (EqualsIgnoreCase(keys[k], key)) return values[k];
    }
    return std::nullopt;
  };
  auto rate = [&](std::string_view key) -> double {
    const std::optional<std::string_view> v = value_of(key);
    if (!v) {
      table.warnings.push_back(fmt::format("header has no {}", key));
      return 0.0;
    }
    const std::optional<double> d = ParseDouble(*v);
    if (!d || !std::isfinite(*d) || *d <= 0) {
      table.warnings.push_back(fmt::format("line {}: {}={} is not a positive rate; using 0", line_no(value_index),
                                           key, Quote(*v)));
      return 0.0;
    }
    return *d;
  };
  auto count = [&](std::string_view key) -> std::optional<int64_t> {
    const std::optional<std::string_view> v = value_of(key);
    if (!v) return std::nullopt;
    const std::optional<int64_t> n = internal::ParseInteger(*v);
    if (!n) {
      throw InputError::AtLine(file, line_no(value_index),
                               fmt::format("{}: expected a whole number, got {}", key, Quote(*v)));
    }
    if (*n < 0 || *n > kMaxHeaderCount) {
      throw InputError::AtLine(file, line_no(value_index),
                               fmt::format("absurd {}={}: expected a count between 0 and {}", key, *n,
                                           kMaxHeaderCount));
    }
    return n;
  };
  table.data_rate_hz = rate("DataRate");
  table.camera_rate_hz = rate("CameraRate");
  table.orig_data_rate_hz = value_of("OrigDataRate") ? rate("OrigDataRate") : table.data_rate_hz;
  h.frames = count("NumFrames");
  h.markers = count("NumMarkers");
  // OrigDataStartFrame and OrigNumFrames describe the original capture; nothing here
  // depends on them, so they are not checked.
  const std::optional<std::string_view> units = value_of("Units");
  if (!units) {
    throw InputError::AtLine(file, line_no(key_index),
                             "header has no Units; expected Units mm, cm or m among the header keys");
  }
  h.scale = MetresPerUnit(*units);
  if (h.scale == 0.0) {
    throw InputError::AtLine(file, line_no(value_index),
                             "unknown units " + Quote(*units) + ": expected mm, cm or m");
  }
  table.units = std::string(Trim(*units));

  // Marker names: the non-empty cells after Frame# and Time (writers disagree on how many
  // empty cells follow each name, so positions are not trusted).
  {
    std::vector<std::string_view> fields = SplitRow(lines[names_index]);
    DropTrailingBlanks(fields);
    if (fields.size() < 2 || !EqualsIgnoreCase(Trim(fields[0]), "Frame#") ||
        !EqualsIgnoreCase(Trim(fields[1]), "Time")) {
      throw InputError::AtLine(file, line_no(names_index),
                               "expected the marker-name line to start with 'Frame#' and 'Time', got " +
                                   Quote(lines[names_index]));
    }
    for (std::size_t f = 2; f < fields.size(); ++f) {
      const std::string_view name = Trim(fields[f]);
      if (!name.empty()) table.marker_names.emplace_back(name);
    }
  }
  h.data_index = names_index + 1;
  if (h.data_index < lines.size() && !LooksNumeric(lines[h.data_index])) {
    // The X1 Y1 Z1 ... line: it may reveal markers that have no name.
    const std::size_t coordinates = SplitAny(lines[h.data_index], " \t").size();
    if (coordinates % 3 != 0) {
      table.warnings.push_back(fmt::format("line {}: {} coordinate labels, not a multiple of 3",
                                           line_no(h.data_index), coordinates));
    }
    const std::size_t triples = coordinates / 3;
    if (triples > table.marker_names.size()) {
      table.warnings.push_back(fmt::format("line {}: {} coordinate triples but only {} marker names; naming "
                                           "the rest Unlabeled<N>",
                                           line_no(h.data_index), triples, table.marker_names.size()));
      NameUnlabeled(table.marker_names, triples);
    }
    ++h.data_index;
  }
  return h;
}

// The data rows, one at a time, with the counts the closing warnings report.
class TrcRows {
 public:
  TrcRows(const std::string& file, const TrcHeader& header, std::size_t num_markers)
      : file_(file), header_(header), n_markers_(num_markers) {}

  // Appends the row at `index` (0-based line) to `table`'s frame numbers and times and
  // `xyz` (3 per marker, metres, NaN where missing). Blank lines are skipped. Returns
  // false, adding nothing, when the row has more cells than the markers (only a reader
  // that named the markers from the widest row can read it).
  bool Parse(std::string_view line, std::size_t index, MarkerTable& table, std::vector<double>& xyz) {
    if (IsBlank(line)) return true;
    const auto line_no = static_cast<int64_t>(index + 1);
    const std::size_t n_cells = 3 * n_markers_;
    SplitInto(line, fields_);
    DropTrailingBlanks(fields_);
    if (fields_.size() > 2 + n_cells) return false;
    if (fields_.size() < 2) {
      throw InputError::AtLine(file_, line_no,
                               fmt::format("expected at least the Frame# and Time cells, got {} cell(s)", fields_.size()));
    }
    const std::optional<int64_t> frame = internal::ParseInteger(fields_[0]);
    if (!frame || *frame < std::numeric_limits<int>::min() || *frame > std::numeric_limits<int>::max()) {
      throw InputError::AtLine(file_, line_no,
                               "non-numeric cell " + Quote(fields_[0]) + " in column 'Frame#': expected a frame number");
    }
    const std::optional<double> time = ParseDouble(fields_[1]);
    if (!time || !std::isfinite(*time)) {
      throw InputError::AtLine(file_, line_no,
                               "non-numeric cell " + Quote(fields_[1]) + " in column 'Time': expected a finite time");
    }
    if (unsplit_cells_ < 2 + n_cells) ++short_rows_;
    if (frames_ > 0 && !(*time > previous_time_)) ++time_not_increasing_;
    previous_time_ = *time;
    ++frames_;
    table.frame_numbers.push_back(static_cast<int>(*frame));
    table.time_s.push_back(*time);

    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t m = 0; m < n_markers_; ++m) {
      double p[3];
      int present = 0;
      for (int c = 0; c < 3; ++c) {
        const std::size_t f = 2 + 3 * m + static_cast<std::size_t>(c);
        const std::string_view cell = f < fields_.size() ? Trim(fields_[f]) : std::string_view();
        p[c] = nan;
        if (cell.empty()) continue;
        const std::optional<double> v = ParseDouble(cell);
        if (!v) {
          throw InputError::AtLine(file_, line_no,
                                   fmt::format("non-numeric cell {} for marker '{}' {}: expected a number, "
                                               "an empty cell or NaN",
                                               Quote(cell), table.marker_names[m], "XYZ"[c]));
        }
        if (std::isinf(*v)) {
          throw InputError::AtLine(file_, line_no,
                                   fmt::format("infinite coordinate {} for marker '{}' {}", Quote(cell),
                                               table.marker_names[m], "XYZ"[c]));
        }
        if (std::isnan(*v)) continue;
        p[c] = *v * header_.scale;
        ++present;
      }
      if (present != 3) {
        if (present != 0) ++partial_markers_;
        p[0] = p[1] = p[2] = nan;
      }
      xyz.insert(xyz.end(), p, p + 3);
    }
    return true;
  }

  // The warnings of the whole file, after its last row.
  void Finish(MarkerTable& table) const {
    if (header_.frames && static_cast<std::size_t>(*header_.frames) != frames_) {
      table.warnings.push_back(fmt::format("header says NumFrames={}, the data hold {} frames; following the data",
                                           *header_.frames, frames_));
    }
    if (header_.markers && static_cast<std::size_t>(*header_.markers) != n_markers_) {
      table.warnings.push_back(fmt::format(
          "header says NumMarkers={}, the marker-name line has {} markers; following the names", *header_.markers,
          n_markers_));
    }
    if (short_rows_ > 0) {
      table.warnings.push_back(fmt::format("{} row(s) end before the last marker; the markers they lack are missing",
                                           short_rows_));
    }
    if (partial_markers_ > 0) {
      table.warnings.push_back(fmt::format(
          "{} marker sample(s) had only some of X, Y, Z; they are treated as missing", partial_markers_));
    }
    if (time_not_increasing_ > 0) {
      table.warnings.push_back(fmt::format("time does not increase on {} row(s)", time_not_increasing_));
    }
  }

 private:
  // SplitRow into a reused vector (no allocation per row once it has grown).
  void SplitInto(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    if (line.find('\t') != std::string_view::npos) {
      std::size_t start = 0;
      for (;;) {
        const std::size_t tab = line.find('\t', start);
        out.push_back(line.substr(start, tab == std::string_view::npos ? std::string_view::npos : tab - start));
        if (tab == std::string_view::npos) break;
        start = tab + 1;
      }
    } else {
      out = SplitAny(line, " ");
    }
    unsplit_cells_ = out.size();
  }

  const std::string& file_;
  TrcHeader header_;
  std::size_t n_markers_;
  std::vector<std::string_view> fields_;
  std::size_t unsplit_cells_ = 0, frames_ = 0;
  double previous_time_ = 0.0;
  int64_t short_rows_ = 0, partial_markers_ = 0, time_not_increasing_ = 0;
};

}  // namespace

MarkerTable ParseTrc(std::string_view text, const std::string& file) {
  const std::vector<std::string_view> lines = internal::SplitLines(text);
  MarkerTable table;
  const TrcHeader header = ParseTrcHeader(lines, file, table);
  // Rows wider than the names (NumMarkers 0, markers added while recording): read every
  // column, as Motion Analysis' and Vicon's exports are read elsewhere.
  if (const std::size_t widest = WidestRow(lines, header.data_index); widest > 2 + 3 * table.marker_names.size()) {
    const std::size_t markers = (widest - 2 + 2) / 3;
    table.warnings.push_back(fmt::format("rows hold up to {} cells, more than Frame#, Time and 3 x {} named markers; "
                                         "naming the other {} markers Unlabeled<N>",
                                         widest, table.marker_names.size(), markers - table.marker_names.size()));
    NameUnlabeled(table.marker_names, markers);
  }
  if (auto w = internal::DuplicateWarning(table.marker_names, "marker name", "MarkerIndex() finds the first")) {
    table.warnings.push_back(std::move(*w));
  }
  const std::size_t n_markers = table.marker_names.size();
  TrcRows rows(file, header, n_markers);
  std::vector<double> row_major;
  for (std::size_t r = header.data_index; r < lines.size(); ++r) {
    if (!rows.Parse(lines[r], r, table, row_major)) {
      throw std::logic_error("TRC row wider than the widest row");  // WidestRow named every column
    }
  }
  const std::size_t n_frames = table.time_s.size();
  table.xyz_m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      row_major.data(), static_cast<Eigen::Index>(n_frames), static_cast<Eigen::Index>(3 * n_markers));
  rows.Finish(table);
  return table;
}

MarkerTable ReadTrc(const std::filesystem::path& path) { return ParseTrc(ReadFile(path), path.string()); }

// --- TrcReader ----------------------------------------------------------------------

namespace {
constexpr std::size_t kReadBytes = std::size_t(1) << 20;
// The longest line a TRC may have (a row of 64 MiB would be over a million markers): a
// reader of blocks must not hold a whole damaged file as one line.
constexpr std::size_t kMaxLineBytes = std::size_t(64) << 20;
}  // namespace

struct TrcReader::State {
  TrcHeader header;
  std::optional<TrcRows> rows;
  std::vector<std::string_view> head;  // the header's lines and the rows read with them
  std::vector<std::string> head_text;
  std::size_t head_next = 0;           // next of `head` to hand out as a row
  std::string buffer;                  // bytes read, from `start` on not yet split
  std::size_t start = 0;
  std::string line;                    // a line that crossed a block boundary
  std::size_t line_index = 0;          // 0-based index of the next line
  bool eof = false, first_block = true, skip_lf = false;
  std::vector<double> xyz;
  MarkerTable finished;                // the closing warnings, once the rows are done
  bool done = false;
};

TrcReader::TrcReader(const std::filesystem::path& path) : file_(path.string()), state_(std::make_unique<State>()) {
  in_ = std::fopen(file_.c_str(), "rb");
  if (!in_) throw ResourceError(file_ + ": cannot open for reading");
  Rewind();
}

TrcReader::~TrcReader() {
  if (in_) std::fclose(in_);
}

// The next line as SplitLines cuts them (LF, CRLF or lone CR; a UTF-8 BOM dropped).
bool TrcReader::NextLine(std::string_view& line) {
  State& s = *state_;
  s.line.clear();
  for (;;) {
    if (s.start == s.buffer.size()) {
      if (s.eof) break;
      s.buffer.resize(kReadBytes);
      const std::size_t n = std::fread(s.buffer.data(), 1, kReadBytes, in_);
      if (n < kReadBytes && std::ferror(in_)) throw ResourceError(file_ + ": read error");
      s.buffer.resize(n);
      s.start = 0;
      s.eof = n < kReadBytes;
      if (s.first_block) {
        s.first_block = false;
        if (s.buffer.size() >= 3 && s.buffer.compare(0, 3, "\xEF\xBB\xBF") == 0) s.start = 3;
      }
      if (s.skip_lf && s.start < s.buffer.size() && s.buffer[s.start] == '\n') ++s.start;
      s.skip_lf = false;
      continue;
    }
    const char* begin = s.buffer.data() + s.start;
    const char* end = s.buffer.data() + s.buffer.size();
    const char* p = begin;
    while (p != end && *p != '\n' && *p != '\r') ++p;
    if (p == end) {  // the line goes on in the next block
      s.line.append(begin, p);
      s.start = s.buffer.size();
      if (s.line.size() > kMaxLineBytes) {
        throw InputError::AtLine(file_, static_cast<int64_t>(s.line_index + 1),
                                 fmt::format("a line longer than {} MiB: not a TRC row (a damaged or binary file?)",
                                             kMaxLineBytes >> 20));
      }
      continue;
    }
    std::size_t next = static_cast<std::size_t>(p - s.buffer.data()) + 1;
    if (*p == '\r') {
      if (next < s.buffer.size()) {
        if (s.buffer[next] == '\n') ++next;
      } else {
        s.skip_lf = true;
      }
    }
    if (s.line.empty()) {
      line = std::string_view(begin, static_cast<std::size_t>(p - begin));
    } else {
      s.line.append(begin, p);
      line = s.line;
    }
    s.start = next;
    ++s.line_index;
    return true;
  }
  if (s.line.empty()) return false;  // the file ended with a line break (or is empty)
  line = s.line;
  ++s.line_index;
  return true;
}

void TrcReader::Rewind() {
  State& s = *state_;
  std::rewind(in_);
  s.buffer.clear();
  s.start = 0;
  s.line_index = 0;
  s.eof = false;
  s.first_block = true;
  s.skip_lf = false;
  s.done = false;
  // The header from its first non-blank line and the four after it.
  s.head_text.clear();
  std::string_view line;
  std::size_t counted = 0;  // lines from the first non-blank one
  bool seen = false;
  while (counted < 5 && NextLine(line)) {
    seen = seen || !IsBlank(line);
    if (seen) ++counted;
    s.head_text.emplace_back(line);
  }
  s.head.assign(s.head_text.begin(), s.head_text.end());
  header_ = MarkerTable{};
  s.header = ParseTrcHeader(s.head, file_, header_);
  if (auto w = internal::DuplicateWarning(header_.marker_names, "marker name", "MarkerIndex() finds the first")) {
    header_.warnings.push_back(std::move(*w));
  }
  s.head_next = s.header.data_index;
  s.rows.emplace(file_, s.header, header_.marker_names.size());
}

bool TrcReader::Next(MarkerTable& rows, std::size_t max_frames) {
  State& s = *state_;
  rows.frame_numbers.clear();
  rows.time_s.clear();
  s.xyz.clear();
  if (!s.done) {
    std::string_view line;
    while (header_.time_s.size() < max_frames) {  // Parse() appends to the header's table
      std::size_t index = 0;
      if (s.head_next < s.head.size()) {
        index = s.head_next;
        line = s.head[s.head_next++];
      } else if (NextLine(line)) {
        index = s.line_index - 1;
      } else {
        s.done = true;
        s.finished = header_;
        s.rows->Finish(s.finished);
        break;
      }
      if (!s.rows->Parse(line, index, header_, s.xyz)) {
        throw TrcNeedsWholeFile(fmt::format("{}:{}: more cells than the marker-name line names", file_, index + 1));
      }
    }
  }
  // Parse() appended the rows to the header's table: move them out.
  rows.frame_numbers.swap(header_.frame_numbers);
  rows.time_s.swap(header_.time_s);
  header_.frame_numbers.clear();
  header_.time_s.clear();
  const auto n = static_cast<Eigen::Index>(rows.time_s.size());
  rows.xyz_m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      s.xyz.data(), n, static_cast<Eigen::Index>(3 * header_.marker_names.size()));
  return n > 0;
}

std::vector<std::string> TrcReader::warnings() const {
  return state_->done ? state_->finished.warnings : header_.warnings;
}

std::string FormatTrc(const MarkerTable& table, std::string_view units, std::string_view file_name) {
  const double metres_per_unit = MetresPerUnit(units);
  if (metres_per_unit == 0.0) {
    throw InputError("TRC writer: unknown units " + Quote(units) + "; expected mm, cm or m");
  }
  const std::size_t n_frames = table.time_s.size();
  const std::size_t n_markers = table.marker_names.size();
  if (static_cast<std::size_t>(table.xyz_m.rows()) != n_frames ||
      static_cast<std::size_t>(table.xyz_m.cols()) != 3 * n_markers) {
    throw InputError(fmt::format("TRC writer: xyz_m is {}x{}, expected {}x{} (frames x 3*markers)",
                                 table.xyz_m.rows(), table.xyz_m.cols(), n_frames, 3 * n_markers));
  }
  if (!table.frame_numbers.empty() && table.frame_numbers.size() != n_frames) {
    throw InputError(fmt::format("TRC writer: {} frame numbers for {} frames", table.frame_numbers.size(),
                                 n_frames));
  }
  if (!std::isfinite(table.data_rate_hz) || table.data_rate_hz <= 0) {
    throw InputError(fmt::format("TRC writer: data_rate_hz = {} is not a positive rate", table.data_rate_hz));
  }
  for (const auto& name : table.marker_names) internal::CheckWritableLabel(name, "TRC writer");
  if (file_name.find_first_of("\t\r\n") != std::string_view::npos) {
    throw InputError("TRC writer: file name " + Quote(file_name) + " cannot be written");
  }
  const double camera_rate = table.camera_rate_hz > 0 ? table.camera_rate_hz : table.data_rate_hz;
  const double orig_rate = table.orig_data_rate_hz > 0 ? table.orig_data_rate_hz : table.data_rate_hz;
  auto frame_number = [&](std::size_t f) {
    return table.frame_numbers.empty() ? static_cast<int>(f) + 1 : table.frame_numbers[f];
  };

  std::string out;
  out.reserve(256 + n_frames * (16 + n_markers * 3 * 12));
  fmt::format_to(std::back_inserter(out), "PathFileType\t4\t(X/Y/Z)\t{}\n", file_name);
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  fmt::format_to(std::back_inserter(out), "{:.12g}\t{:.12g}\t{}\t{}\t{}\t{:.12g}\t{}\t{}\n", table.data_rate_hz,
                 camera_rate, n_frames, n_markers, Trim(units), orig_rate, n_frames ? frame_number(0) : 1, n_frames);
  out += "Frame#\tTime";
  for (const auto& name : table.marker_names) out += "\t" + name + "\t\t";
  out += "\n\t";
  for (std::size_t m = 0; m < n_markers; ++m) fmt::format_to(std::back_inserter(out), "\tX{0}\tY{0}\tZ{0}", m + 1);
  out += "\n\n";
  for (std::size_t f = 0; f < n_frames; ++f) {
    const double t = table.time_s[f];
    if (!std::isfinite(t)) throw InputError(fmt::format("TRC writer: time_s[{}] = {} is not finite", f, t));
    fmt::format_to(std::back_inserter(out), "{}\t{:.12g}", frame_number(f), t);
    for (std::size_t m = 0; m < n_markers; ++m) {
      const Eigen::Vector3d p =
          table.xyz_m.block<1, 3>(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(3 * m)).transpose();
      if (p.array().isNaN().any()) {
        out += "\t\t\t";
        continue;
      }
      const Eigen::Vector3d in_units = p / metres_per_unit;
      if (!in_units.allFinite()) {
        throw InputError(fmt::format("TRC writer: marker '{}' at frame {} is infinite in {}", table.marker_names[m], f,
                                     Trim(units)));
      }
      fmt::format_to(std::back_inserter(out), "\t{:.12g}\t{:.12g}\t{:.12g}", in_units(0), in_units(1), in_units(2));
    }
    out += "\n";
  }
  return out;
}

void WriteTrc(const std::filesystem::path& path, const MarkerTable& table, std::string_view units) {
  WriteFileAtomic(path, FormatTrc(table, units, path.filename().string()));
}

}  // namespace kinefit::io
