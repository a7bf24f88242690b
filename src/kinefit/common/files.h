// File helpers shared by every reader and writer.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace kinefit {

// Writes `content` to `path` atomically: into a temporary file in the same directory,
// then renamed over `path`, so a crash or an error never leaves a half-written output.
// Creates missing parent directories. Throws InputError naming the path when it cannot
// be written (permissions), ResourceError when the disk or a file-size limit is full.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

// WriteFileAtomic a piece at a time, for outputs written as they are computed: the pieces
// go to a temporary file beside `path`, which Commit() syncs and renames into place; the
// destructor removes it when Commit() was not reached. Throws as WriteFileAtomic does.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::filesystem::path& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void Write(std::string_view piece);
  void Commit();
  const std::filesystem::path& path() const { return path_; }

 private:
  void Fail(const std::string& what, int err);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
};

// Reads a whole file. Throws InputError("FILE: cannot open ...") when it cannot, and
// refuses files larger than `max_bytes` (bounded memory on absurd inputs) and anything
// that is not a regular file (a FIFO or a device would block or never end).
std::string ReadFile(const std::filesystem::path& path, std::size_t max_bytes = std::size_t(1) << 31);
// The first `head_bytes` of a file (fewer if it is shorter), with ReadFile's checks: lets
// a reader reject a file by its header before reading all of it.
std::string ReadFileHead(const std::filesystem::path& path, std::size_t head_bytes,
                         std::size_t max_bytes = std::size_t(1) << 31);

// Throws InputError unless `path` names an existing regular file or directory; says what
// it is instead (FIFO, device, symbolic-link loop, missing).
void RequireFileOrDirectory(const std::filesystem::path& path);

}  // namespace kinefit
