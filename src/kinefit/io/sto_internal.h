// Internal: the header and label line of an OpenSim .sto, shared by the numeric and the
// OpenSense quaternion readers. Not part of the public API.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace kinefit::io::internal {

struct StoHeader {
  std::string name;
  bool in_degrees = false;
  std::vector<std::pair<std::string, std::string>> header;  // without nRows, nColumns, inDegrees
  std::vector<std::string> comments;
  std::optional<int64_t> n_rows, n_columns;  // as declared (advisory)
  std::vector<std::string> labels;           // without "time"
  std::size_t first_row = 0;                 // index into the lines of the first data row
  std::vector<std::string> warnings;
};

// Parses everything up to and including the "time ..." label line. Throws InputError for
// a missing 'endheader', a missing 'time' column, a bad inDegrees, an empty label.
StoHeader ParseStoHeader(const std::vector<std::string_view>& lines, const std::string& file);

}  // namespace kinefit::io::internal
