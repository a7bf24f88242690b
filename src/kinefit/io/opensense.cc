#include "kinefit/io/opensense.h"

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

using internal::IsBlank;
using internal::Quote;

int OrientationTable::Column(std::string_view label) const {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == label) return static_cast<int>(i);
  }
  return -1;
}

namespace {
// Norms further than this from 1 are reported: a sign of a wrong column order or units,
// not of print rounding.
constexpr double kNormWarnTolerance = 1e-3;
}  // namespace

OrientationTable ParseOpenSenseQuaternions(std::string_view text, const std::string& file) {
  const std::vector<std::string_view> lines = internal::SplitLines(text);
  internal::StoHeader h = internal::ParseStoHeader(lines, file);
  OrientationTable table;
  table.labels = std::move(h.labels);
  table.warnings = std::move(h.warnings);
  for (const auto& [key, value] : h.header) {
    if (key == "DataRate") {
      const std::optional<double> rate = ParseDouble(value);
      if (rate && std::isfinite(*rate) && *rate > 0) {
        table.rate_hz = *rate;
      } else {
        table.warnings.push_back("DataRate=" + value + " is not a positive rate; rate_hz = 0");
      }
    } else if (key == "DataType" && !internal::EqualsIgnoreCase(value, "Quaternion")) {
      table.warnings.push_back("DataType=" + value + ", expected Quaternion; reading the cells as w,x,y,z anyway");
    }
  }
  if (table.rate_hz == 0 && h.header.end() == std::find_if(h.header.begin(), h.header.end(),
                                                           [](const auto& kv) { return kv.first == "DataRate"; })) {
    table.warnings.push_back("header has no DataRate; rate_hz = 0");
  }

  const std::size_t n_labels = table.labels.size();
  int64_t renormalised = 0;
  double worst_norm_error = 0;
  for (std::size_t i = h.first_row; i < lines.size(); ++i) {
    if (IsBlank(lines[i])) continue;
    const int64_t line_no = static_cast<int64_t>(i + 1);
    std::vector<std::string_view> cells =
        lines[i].find('\t') != std::string_view::npos ? SplitEach(lines[i], '\t') : SplitAny(lines[i], " ");
    while (!cells.empty() && Trim(cells.back()).empty()) cells.pop_back();
    if (cells.size() != n_labels + 1) {
      throw InputError::AtLine(file, line_no,
                               fmt::format("wrong number of columns: expected {} (time + {} quaternions), got {}",
                                           n_labels + 1, n_labels, cells.size()));
    }
    const std::optional<double> t = ParseDouble(cells[0]);
    if (!t || !std::isfinite(*t)) {
      throw InputError::AtLine(file, line_no,
                               "bad number " + Quote(Trim(cells[0])) + " in column 'time': expected a finite time");
    }
    if (!table.time_s.empty() && !(*t > table.time_s.back())) {
      throw InputError::AtLine(file, line_no,
                               fmt::format("non-monotonic time: {} does not follow the previous row's {}; expected "
                                           "strictly increasing times",
                                           *t, table.time_s.back()));
    }
    table.time_s.push_back(*t);
    for (std::size_t k = 0; k < n_labels; ++k) {
      const std::string_view cell = Trim(cells[k + 1]);
      const std::vector<std::string_view> parts = SplitEach(cell, ',');
      double wxyz[4];
      bool ok = parts.size() == 4;
      for (std::size_t p = 0; ok && p < 4; ++p) {
        const std::optional<double> v = ParseDouble(parts[p]);
        ok = v.has_value();
        if (ok) wxyz[p] = *v;
      }
      if (!ok) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("bad quaternion {} in column '{}': expected four numbers 'w,x,y,z'",
                                             Quote(cell), table.labels[k]));
      }
      Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
      if (!q.coeffs().allFinite()) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("non-finite quaternion {} in column '{}': expected finite w,x,y,z",
                                             Quote(cell), table.labels[k]));
      }
      const double norm = q.norm();
      if (!(norm > 0) || !std::isfinite(norm)) {
        throw InputError::AtLine(file, line_no,
                                 fmt::format("zero-norm quaternion {} in column '{}': not a rotation", Quote(cell),
                                             table.labels[k]));
      }
      if (std::abs(norm - 1.0) > kNormWarnTolerance) {
        ++renormalised;
        worst_norm_error = std::max(worst_norm_error, std::abs(norm - 1.0));
      }
      q.coeffs() /= norm;
      table.q.push_back(q);
    }
  }
  if (renormalised > 0) {
    table.warnings.push_back(fmt::format("renormalised {} quaternion(s) whose norm was off by more than {} "
                                         "(worst {:.3g})",
                                         renormalised, kNormWarnTolerance, worst_norm_error));
  }
  if (h.n_rows && static_cast<std::size_t>(*h.n_rows) != table.time_s.size()) {
    table.warnings.push_back(fmt::format("header says nRows={}, the data hold {} rows; following the data", *h.n_rows,
                                         table.time_s.size()));
  }
  if (h.n_columns && static_cast<std::size_t>(*h.n_columns) != n_labels + 1) {
    table.warnings.push_back(fmt::format("header says nColumns={}, the data hold {} columns (with time); following "
                                         "the data",
                                         *h.n_columns, n_labels + 1));
  }
  return table;
}

OrientationTable ReadOpenSenseQuaternions(const std::filesystem::path& path) {
  return ParseOpenSenseQuaternions(ReadFile(path), path.string());
}

std::string FormatOpenSenseQuaternions(const OrientationTable& table) {
  const std::size_t n_frames = table.time_s.size();
  const std::size_t n_labels = table.labels.size();
  if (table.q.size() != n_frames * n_labels) {
    throw InputError(fmt::format("OpenSense writer: {} quaternions, expected {} frames x {} labels = {}",
                                 table.q.size(), n_frames, n_labels, n_frames * n_labels));
  }
  if (!std::isfinite(table.rate_hz) || table.rate_hz < 0) {
    throw InputError(fmt::format("OpenSense writer: rate_hz = {} is not a rate", table.rate_hz));
  }
  for (const auto& label : table.labels) internal::CheckWritableLabel(label, "OpenSense writer");
  std::string out;
  out.reserve(128 + n_frames * (12 + n_labels * 64));
  fmt::format_to(std::back_inserter(out), "DataRate={:.12g}\nDataType=Quaternion\nversion=3\nendheader\ntime",
                 table.rate_hz);
  for (const auto& label : table.labels) out += "\t" + label;
  out += "\n";
  for (std::size_t f = 0; f < n_frames; ++f) {
    const double t = table.time_s[f];
    if (!std::isfinite(t) || (f > 0 && !(t > table.time_s[f - 1]))) {
      throw InputError(fmt::format("OpenSense writer: time_s[{}] = {} is not finite and strictly increasing", f, t));
    }
    fmt::format_to(std::back_inserter(out), "{:.12g}", t);
    for (std::size_t k = 0; k < n_labels; ++k) {
      const Eigen::Quaterniond& q = table.q[f * n_labels + k];
      const double norm = q.norm();
      if (!q.coeffs().allFinite() || !(norm > 0)) {
        throw InputError(fmt::format("OpenSense writer: quaternion at frame {} column '{}' is not a rotation", f,
                                     table.labels[k]));
      }
      fmt::format_to(std::back_inserter(out), "\t{:.15g},{:.15g},{:.15g},{:.15g}", q.w(), q.x(), q.y(), q.z());
    }
    out += "\n";
  }
  return out;
}

void WriteOpenSenseQuaternions(const std::filesystem::path& path, const OrientationTable& table) {
  WriteFileAtomic(path, FormatOpenSenseQuaternions(table));
}

}  // namespace kinefit::io
