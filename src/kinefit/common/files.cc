#include "kinefit/common/files.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include "kinefit/common/error.h"

namespace kinefit {

void WriteFileAtomic(const std::filesystem::path& path, std::string_view content) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) {
      throw InputError::InFile(path.string(), "cannot create directory " + path.parent_path().string() +
                                                  ": " + ec.message());
    }
  }
  std::random_device rd;
  fs::path tmp = path;
  tmp += ".tmp" + std::to_string(rd() % 1000000);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError::InFile(path.string(), std::string("cannot write: ") + std::strerror(errno));
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw InputError::InFile(path.string(), "write failed (disk full?)");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError::InFile(path.string(), "cannot move the finished file into place: " + ec.message());
  }
}

namespace {

// Opening a FIFO or a device for reading blocks (or never ends): refuse anything that is
// not a regular file before opening it.
void CheckRegularFile(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw InputError::InFile(path.string(), std::string("cannot open: ") +
                                                (ec ? ec.message() : std::string("no such file or directory")));
  }
  if (std::filesystem::is_directory(status)) {
    throw InputError::InFile(path.string(), "is a directory, expected a file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw InputError::InFile(path.string(), "is not a regular file (a FIFO, socket or device?); expected a file on disk");
  }
}

}  // namespace

std::string ReadFile(const std::filesystem::path& path, std::size_t max_bytes) {
  return ReadFileHead(path, max_bytes, max_bytes);
}

std::string ReadFileHead(const std::filesystem::path& path, std::size_t head_bytes, std::size_t max_bytes) {
  CheckRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError::InFile(path.string(), std::string("cannot open: ") + std::strerror(errno));
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw InputError::InFile(path.string(), "cannot determine the file size");
  if (static_cast<std::size_t>(size) > max_bytes) {
    throw InputError::InFile(path.string(), "file is " + std::to_string(size) + " bytes, more than the limit of " +
                                                std::to_string(max_bytes));
  }
  const std::size_t n = std::min(static_cast<std::size_t>(size), head_bytes);
  std::string data(n, '\0');
  in.seekg(0, std::ios::beg);
  in.read(data.data(), static_cast<std::streamsize>(n));
  if (!in) throw InputError::InFile(path.string(), "read failed");
  return data;
}

}  // namespace kinefit
