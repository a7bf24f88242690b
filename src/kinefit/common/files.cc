#include "kinefit/common/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <random>

#include "kinefit/common/error.h"

namespace kinefit {

namespace {

// Errors of the environment (retry elsewhere) versus errors of the request.
[[noreturn]] void ThrowWriteError(const std::filesystem::path& path, const std::string& what, int err) {
  const std::string msg = what + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT || err == EFBIG || err == ENOMEM) {
    throw ResourceError(path.string() + ": " + msg + " (free space, raise the file-size limit, or write elsewhere)");
  }
  throw InputError::InFile(path.string(), msg + " (choose a writable output location)");
}

std::string KindOf(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISDIR(mode)) return "a directory";
  return "not a regular file";
}

struct stat StatOrThrow(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw InputError::InFile(path.string(), std::string("cannot open: ") + std::strerror(err) +
                                                (err == ELOOP ? " (a loop of symbolic links)" : ""));
  }
  return st;
}

}  // namespace

void RequireFileOrDirectory(const std::filesystem::path& path) {
  const struct stat st = StatOrThrow(path);
  if (!S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    throw InputError::InFile(path.string(), "is " + KindOf(st.st_mode) + ", not a file kinefit can read");
  }
}

AtomicFileWriter::AtomicFileWriter(const std::filesystem::path& path) : path_(path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) ThrowWriteError(path, "cannot create directory " + path.parent_path().string(), ec.value());
  }
  std::random_device rd;
  tmp_ = path;
  tmp_ += ".tmp" + std::to_string(rd() % 1000000);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) ThrowWriteError(path, "cannot write", errno);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void AtomicFileWriter::Fail(const std::string& what, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  ThrowWriteError(path_, what, err);
}

void AtomicFileWriter::Write(std::string_view content) {
  if (fd_ < 0) throw Error("internal error: " + path_.string() + " written after it was committed");
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd_, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail("write failed", n < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(n);
  }
}

void AtomicFileWriter::Commit() {
  // On disk before the rename: a crash then leaves the old file or the whole new one.
  if (::fsync(fd_) != 0) Fail("write failed", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    ThrowWriteError(path_, "write failed", err);
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    ThrowWriteError(path_, "cannot move the finished file into place", err);
  }
}

void WriteFileAtomic(const std::filesystem::path& path, std::string_view content) {
  AtomicFileWriter w(path);
  w.Write(content);
  w.Commit();
}

std::string ReadFile(const std::filesystem::path& path, std::size_t max_bytes) {
  return ReadFileHead(path, max_bytes, max_bytes);
}

std::string ReadFileHead(const std::filesystem::path& path, std::size_t head_bytes, std::size_t max_bytes) {
  const struct stat st = StatOrThrow(path);
  if (!S_ISREG(st.st_mode)) {
    throw InputError::InFile(path.string(), "is " + KindOf(st.st_mode) + ", not a regular file: give the file itself");
  }
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    throw InputError::InFile(path.string(), "file is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                                                std::to_string(max_bytes));
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError::InFile(path.string(), std::string("cannot open: ") + std::strerror(errno));
  std::string data(std::min(static_cast<std::size_t>(st.st_size), head_bytes), '\0');
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::read(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (done != data.size()) throw InputError::InFile(path.string(), "read failed (the file changed while it was read?)");
  return data;
}

}  // namespace kinefit
