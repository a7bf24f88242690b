// OpenSim numeric tables: .sto (storage) and .mot (motion) files.
//
//   truth                      <- optional name line (no '=')
//   version=1
//   nRows=3                    <- advisory: the reader follows the data and warns
//   nColumns=3                 <- counts the time column
//   inDegrees=yes
//   endheader
//   time  q1  q2               <- tab (or space) separated labels, first is "time"
//   0     1   2
//
// The table is a plain value: it knows nothing about models. Angles stay in the file's
// unit; `in_degrees` says which (callers convert to radians).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace kinefit::io {

struct NumericTable {
  std::string name;      // first header line (e.g. "truth"); empty when the file has none
  bool in_degrees = false;  // header inDegrees=yes/no
  // Other key=value header lines, in file order (version, DataType, DataRate, ...).
  // nRows, nColumns and inDegrees are not kept here: the writer derives them.
  std::vector<std::pair<std::string, std::string>> header;
  // Header lines that are not key=value (e.g. "Units are S.I. units"), in order.
  std::vector<std::string> comments;
  std::vector<std::string> labels;  // column labels WITHOUT "time"
  std::vector<double> time_s;       // one per row, strictly increasing
  Eigen::MatrixXd values;           // rows = time_s.size(), cols = labels.size()
  // Things the reader tolerated (header counts that disagree with the data, ...).
  std::vector<std::string> warnings;

  // Index into `labels` / column of `values`; -1 if absent.
  int Column(std::string_view label) const;
  // Value of a header key (first match), or nullptr.
  const std::string* HeaderValue(std::string_view key) const;
};

// Reads .sto and .mot files (OpenSim 3/4 headers, and header-less files whose first line
// is the "time ..." label line). Throws InputError("FILE:LINE: ...") on bad input; the
// only non-finite values read are rows of NaN in every column but time (a frame without
// a result: AppendStoNaNRow).
NumericTable ReadSto(const std::filesystem::path& path);
// Same, from text already in memory; `name_for_errors` is used in messages.
NumericTable ParseSto(std::string_view text, const std::string& name_for_errors);

// Writes the table atomically. Throws InputError when the table is inconsistent
// (shape mismatch, non-finite values, labels with tabs) — never writes a file that
// ReadSto would refuse.
void WriteSto(const std::filesystem::path& path, const NumericTable& table);
// The text WriteSto writes.
std::string FormatSto(const NumericTable& table);
// The same in pieces, for writers that stream the rows: the header of `table` (its
// values unused) for `n_rows` rows, and one row (`values`: one per label, `stride`
// apart) after the row at `previous_t`. Throw InputError as FormatSto does.
std::string FormatStoHeader(const NumericTable& table, std::size_t n_rows);
void AppendStoRow(std::string& out, const NumericTable& table, std::size_t row, double t, double previous_t,
                  const double* values, std::size_t stride);
// A row of a frame without a result: its time and NaN in every column (ik --fill nan).
void AppendStoNaNRow(std::string& out, const NumericTable& table, std::size_t row, double t, double previous_t);

}  // namespace kinefit::io
