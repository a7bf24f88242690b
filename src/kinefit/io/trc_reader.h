// A TRC file read a block of rows at a time (docs/scale.md, "Streaming"): memory does not
// grow with the file, and the whole-file input limit of ReadTrc does not apply. The rows
// and warnings are those of ReadTrc (trc.h), with the same messages and line numbers.
#pragma once

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kinefit/io/trc.h"

namespace kinefit::io {

// A row wider than the marker-name line: ReadTrc names the extra markers from the widest
// row of the whole file, which a reader of blocks cannot know in advance. Read the file
// with ReadTrc instead.
struct TrcNeedsWholeFile : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class TrcReader {
 public:
  // Opens the file and reads its header. Throws InputError as ReadTrc does, ResourceError
  // when the file cannot be opened.
  explicit TrcReader(const std::filesystem::path& path);
  ~TrcReader();
  TrcReader(const TrcReader&) = delete;
  TrcReader& operator=(const TrcReader&) = delete;

  // Rates, units, marker names and the header's warnings; no rows.
  const MarkerTable& header() const { return header_; }
  // Replaces `rows`'s frame numbers, times and xyz_m with the next rows, at most
  // `max_frames` (the rest of `rows` is the header's). False when no row is left.
  // Throws InputError (the row's line), TrcNeedsWholeFile.
  bool Next(MarkerTable& rows, std::size_t max_frames);
  // Back to the first row.
  void Rewind();
  // ReadTrc's warnings (the header's and the rows'); complete once Next() returned false.
  std::vector<std::string> warnings() const;

 private:
  struct State;
  bool NextLine(std::string_view& line);
  std::string file_;
  std::FILE* in_ = nullptr;
  MarkerTable header_;
  std::unique_ptr<State> state_;
};

}  // namespace kinefit::io
