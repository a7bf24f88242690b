#include "kinefit/io/sto.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/lines.h"
#include "kinefit/io/sto_internal.h"

namespace kinefit::io {

using internal::EqualsIgnoreCase;
using internal::IsBlank;
using internal::Quote;

int NumericTable::Column(std::string_view label) const {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == label) return static_cast<int>(i);
  }
  return -1;
}

const std::string* NumericTable::HeaderValue(std::string_view key) const {
  for (const auto& [k, v] : header) {
    if (k == key) return &v;
  }
  return nullptr;
}

namespace {

// Label line: tab-separated when it has tabs (labels may then hold spaces), else
// whitespace-separated. Trailing empty fields (a trailing tab) are dropped.
std::vector<std::string> SplitLabels(std::string_view line, const std::string& file, int64_t line_no) {
  std::vector<std::string> out;
  if (line.find('\t') != std::string_view::npos) {
    std::vector<std::string_view> fields = SplitEach(line, '\t');
    while (!fields.empty() && Trim(fields.back()).empty()) fields.pop_back();
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view f = Trim(fields[i]);
      if (f.empty()) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("column {} of the label line has an empty label", i + 1));
      }
      out.emplace_back(f);
    }
  } else {
    // Trimmed like tab-separated labels, so a label reads the same after a round trip.
    for (std::string_view f : SplitAny(line, " ")) {
      if (!Trim(f).empty()) out.emplace_back(Trim(f));
    }
  }
  return out;
}

bool StartsWithTimeLabel(std::string_view line) {
  const std::vector<std::string_view> tokens = SplitAny(line, " \t");
  return !tokens.empty() && EqualsIgnoreCase(tokens.front(), "time");
}

}  // namespace

namespace internal {

StoHeader ParseStoHeader(const std::vector<std::string_view>& lines, const std::string& file) {
  StoHeader table;

  // Locate the end of the header.
  std::size_t endheader = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (EqualsIgnoreCase(Trim(lines[i]), "endheader")) {
      endheader = i;
      break;
    }
  }
  std::size_t first_nonblank = 0;
  while (first_nonblank < lines.size() && IsBlank(lines[first_nonblank])) ++first_nonblank;
  if (first_nonblank == lines.size()) {
    throw InputError::AtLine(file, 1, "empty file; expected an OpenSim .sto/.mot table");
  }

  std::size_t label_index = 0;
  if (endheader == lines.size()) {
    // OpenSim's older header-less variant: the label line comes first.
    if (!StartsWithTimeLabel(lines[first_nonblank])) {
      for (std::size_t i = first_nonblank; i < lines.size(); ++i) {
        if (StartsWithTimeLabel(lines[i])) {
          throw InputError::AtLine(file, static_cast<int64_t>(i + 1),
                                   "missing 'endheader': expected the header to end with a line 'endheader' "
                                   "before the 'time ...' label line");
        }
      }
      throw InputError::AtLine(file, static_cast<int64_t>(lines.size()),
                               "missing 'endheader': reached the end of the file without an 'endheader' line "
                               "or a 'time ...' label line");
    }
    table.warnings.push_back("no header (no 'endheader' line); read as a header-less table");
    label_index = first_nonblank;
  } else {
    bool first = true;
    for (std::size_t i = 0; i < endheader; ++i) {
      const std::string_view line = Trim(lines[i]);
      if (line.empty()) continue;
      const std::size_t eq = line.find('=');
      if (eq == std::string_view::npos) {
        if (first) {
          table.name = std::string(line);
        } else {
          table.comments.emplace_back(line);
        }
        first = false;
        continue;
      }
      first = false;
      const std::string key(Trim(line.substr(0, eq)));
      const std::string value(Trim(line.substr(eq + 1)));
      const int64_t line_no = static_cast<int64_t>(i + 1);
      if (key == "nRows" || key == "nColumns") {
        const std::optional<int64_t> n = internal::ParseInteger(value);
        if (!n || *n < 0) {
          table.warnings.push_back(fmt::format("line {}: ignoring {}={} (not a count)", line_no, key, value));
        } else {
          (key == "nRows" ? table.n_rows : table.n_columns) = n;
        }
      } else if (key == "inDegrees") {
        if (EqualsIgnoreCase(value, "yes") || EqualsIgnoreCase(value, "true")) {
          table.in_degrees = true;
        } else if (EqualsIgnoreCase(value, "no") || EqualsIgnoreCase(value, "false")) {
          table.in_degrees = false;
        } else {
          throw InputError::AtLine(file, line_no, "expected inDegrees=yes or inDegrees=no, got inDegrees=" + value);
        }
      } else {
        table.header.emplace_back(key, value);
      }
    }
    label_index = endheader + 1;
    while (label_index < lines.size() && IsBlank(lines[label_index])) ++label_index;
    if (label_index == lines.size()) {
      throw InputError::AtLine(file, static_cast<int64_t>(endheader + 1),
                               "missing 'time' column: no column label line after 'endheader'");
    }
  }

  const int64_t label_line_no = static_cast<int64_t>(label_index + 1);
  std::vector<std::string> labels = SplitLabels(lines[label_index], file, label_line_no);
  if (labels.empty() || !EqualsIgnoreCase(labels.front(), "time")) {
    throw InputError::AtLine(file, label_line_no,
                             "missing 'time' column: expected the label line to start with 'time', got " +
                                 Quote(labels.empty() ? std::string_view() : std::string_view(labels.front())));
  }
  labels.erase(labels.begin());
  if (auto w = internal::DuplicateWarning(labels, "column label", "lookups find the first")) {
    table.warnings.push_back(std::move(*w));
  }
  table.labels = std::move(labels);
  table.first_row = label_index + 1;
  return table;
}

}  // namespace internal

NumericTable ParseSto(std::string_view text, const std::string& file) {
  const std::vector<std::string_view> lines = internal::SplitLines(text);
  internal::StoHeader h = internal::ParseStoHeader(lines, file);
  NumericTable table;
  table.name = std::move(h.name);
  table.in_degrees = h.in_degrees;
  table.header = std::move(h.header);
  table.comments = std::move(h.comments);
  table.warnings = std::move(h.warnings);
  table.labels = std::move(h.labels);
  const std::optional<int64_t> header_rows = h.n_rows, header_columns = h.n_columns;
  const std::size_t label_index = h.first_row - 1;
  const std::size_t n_cols = table.labels.size();

  // Rows.
  std::vector<double> row_major;
  for (std::size_t i = label_index + 1; i < lines.size(); ++i) {
    if (IsBlank(lines[i])) continue;
    const int64_t line_no = static_cast<int64_t>(i + 1);
    const std::vector<std::string_view> tokens = SplitAny(lines[i], " \t");
    if (tokens.size() != n_cols + 1) {
      throw InputError::AtLine(file, line_no,
                               fmt::format("wrong number of columns: expected {} (time + {} labelled columns), got {}",
                                           n_cols + 1, n_cols, tokens.size()));
    }
    // A frame without a result (kinefit ik --fill nan): NaN in every column but time.
    const bool no_result = tokens.size() > 1 && std::all_of(tokens.begin() + 1, tokens.end(), [](std::string_view t) {
      return EqualsIgnoreCase(t, "nan");
    });
    for (std::size_t c = 0; c < tokens.size(); ++c) {
      const std::string_view label = c == 0 ? std::string_view("time") : std::string_view(table.labels[c - 1]);
      const std::optional<double> v = ParseDouble(tokens[c]);
      if (!v) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("bad number {} in column '{}': expected a decimal number",
                                             Quote(tokens[c]), label));
      }
      if (!std::isfinite(*v) && !(no_result && c > 0)) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("non-finite value {} in column '{}': expected a finite number",
                                             Quote(tokens[c]), label));
      }
      if (c == 0) {
        if (!table.time_s.empty() && !(*v > table.time_s.back())) {
          throw InputError::AtLine(file, line_no,
                                   fmt::format("non-monotonic time: {} does not follow the previous row's {}; "
                                               "expected strictly increasing times",
                                               *v, table.time_s.back()));
        }
        table.time_s.push_back(*v);
      } else {
        row_major.push_back(*v);
      }
    }
  }
  const std::size_t n_rows = table.time_s.size();
  table.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      row_major.data(), static_cast<Eigen::Index>(n_rows), static_cast<Eigen::Index>(n_cols));

  if (header_rows && static_cast<std::size_t>(*header_rows) != n_rows) {
    table.warnings.push_back(
        fmt::format("header says nRows={}, the data hold {} rows; following the data", *header_rows, n_rows));
  }
  if (header_columns && static_cast<std::size_t>(*header_columns) != n_cols + 1) {
    table.warnings.push_back(fmt::format(
        "header says nColumns={}, the data hold {} columns (with time); following the data", *header_columns,
        n_cols + 1));
  }
  return table;
}

NumericTable ReadSto(const std::filesystem::path& path) {
  return ParseSto(ReadFile(path), path.string());
}

std::string FormatStoHeader(const NumericTable& table, std::size_t n_rows) {
  const std::size_t n_cols = table.labels.size();
  for (const auto& label : table.labels) internal::CheckWritableLabel(label, "sto table '" + table.name + "'");
  auto check_line = [&](std::string_view s) {
    if (s.find_first_of("\r\n") != std::string_view::npos || EqualsIgnoreCase(Trim(s), "endheader")) {
      throw InputError("sto table '" + table.name + "': header text " + Quote(s) + " cannot be written");
    }
  };
  check_line(table.name);
  if (table.name.find('=') != std::string::npos) {
    throw InputError("sto table '" + table.name + "': the name cannot contain '='");
  }

  std::string out;
  if (!table.name.empty()) out += table.name + "\n";
  // OpenSim expects version first; keep the table's own version (OpenSense uses 3).
  const std::string* version = table.HeaderValue("version");
  out += "version=" + (version ? *version : std::string("1")) + "\n";
  fmt::format_to(std::back_inserter(out), "nRows={}\nnColumns={}\ninDegrees={}\n", n_rows, n_cols + 1,
                 table.in_degrees ? "yes" : "no");
  for (const auto& [key, value] : table.header) {
    check_line(key);
    check_line(value);
    if (key.empty() || key.find('=') != std::string::npos) {
      throw InputError("sto table '" + table.name + "': header key " + Quote(key) + " cannot be written");
    }
    // Written above (version) or derived from the data.
    if (key == "version" || key == "nRows" || key == "nColumns" || key == "inDegrees") continue;
    out += key + "=" + value + "\n";
  }
  for (const auto& comment : table.comments) {
    check_line(comment);
    if (comment.find('=') != std::string::npos || Trim(comment).empty()) {
      throw InputError("sto table '" + table.name + "': header comment " + Quote(comment) +
                       " cannot be written (empty or contains '=')");
    }
    out += comment + "\n";
  }
  out += "endheader\ntime";
  for (const auto& label : table.labels) out += "\t" + label;
  out += "\n";
  return out;
}

void AppendStoRow(std::string& out, const NumericTable& table, std::size_t row, double t, double previous_t,
                  const double* values, std::size_t stride) {
  if (!std::isfinite(t) || (row > 0 && !(t > previous_t))) {
    throw InputError(fmt::format("sto table '{}': time_s[{}] = {} is not finite and strictly increasing", table.name, row, t));
  }
  fmt::format_to(std::back_inserter(out), "{:.12g}", t);
  for (std::size_t c = 0; c < table.labels.size(); ++c) {
    const double v = values[c * stride];
    if (!std::isfinite(v)) {
      throw InputError(fmt::format("sto table '{}': value at row {} column '{}' is {}; .sto cannot hold it", table.name,
                                   row, table.labels[c], v));
    }
    fmt::format_to(std::back_inserter(out), "\t{:.12g}", v);
  }
  out += "\n";
}

void AppendStoNaNRow(std::string& out, const NumericTable& table, std::size_t row, double t, double previous_t) {
  if (!std::isfinite(t) || (row > 0 && !(t > previous_t))) {
    throw InputError(fmt::format("sto table '{}': time_s[{}] = {} is not finite and strictly increasing", table.name, row, t));
  }
  fmt::format_to(std::back_inserter(out), "{:.12g}", t);
  for (std::size_t c = 0; c < table.labels.size(); ++c) out += "\tNaN";
  out += "\n";
}

std::string FormatSto(const NumericTable& table) {
  const std::size_t n_rows = table.time_s.size();
  const std::size_t n_cols = table.labels.size();
  if (static_cast<std::size_t>(table.values.rows()) != n_rows ||
      static_cast<std::size_t>(table.values.cols()) != n_cols) {
    throw InputError(fmt::format("sto table '{}': values are {}x{}, expected {}x{} (time_s x labels)", table.name,
                                 table.values.rows(), table.values.cols(), n_rows, n_cols));
  }
  std::string out = FormatStoHeader(table, n_rows);
  out.reserve(out.size() + n_rows * (n_cols + 1) * 14);
  const auto stride = static_cast<std::size_t>(table.values.outerStride());  // column-major: a row's step
  for (std::size_t r = 0; r < n_rows; ++r) {
    AppendStoRow(out, table, r, table.time_s[r], r > 0 ? table.time_s[r - 1] : 0.0,
                 n_cols ? &table.values(static_cast<Eigen::Index>(r), 0) : nullptr, stride);
  }
  return out;
}

void WriteSto(const std::filesystem::path& path, const NumericTable& table) {
  WriteFileAtomic(path, FormatSto(table));
}

}  // namespace kinefit::io
