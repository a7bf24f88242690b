#include "kinefit/common/output_set.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <fstream>

#include <cctype>
#include <cmath>
#include <optional>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <random>
#include <set>

#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"

namespace kinefit {

namespace fs = std::filesystem;

namespace {

std::string Errno(int err) { return std::strerror(err); }

// flock on OUT/.kinefit.lock; retried when the file was replaced between open and lock
// (a run that just committed swapped the directory under it).
int AcquireLock(const fs::path& lock_path, const std::string& run_id, const fs::path& dir) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw InputError::InFile(dir.string(), "cannot write into the output directory: " + Errno(errno) +
                                                 " (choose a writable output directory)");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[128] = {};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      const std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string("unknown");
      throw ResourceError(dir.string() + ": another kinefit run is writing this output directory (" + holder +
                          "); wait for it to finish or write to another directory");
    }
    struct stat by_fd {}, by_name {};
    if (::fstat(fd, &by_fd) == 0 && ::stat(lock_path.c_str(), &by_name) == 0 && by_fd.st_ino == by_name.st_ino &&
        by_fd.st_dev == by_name.st_dev) {
      const std::string who = fmt::format("pid {}, run {}", ::getpid(), run_id);
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, who.data(), who.size(), 0) < 0) {
        // The lock holds without its note; the note only improves the message of a second run.
      }
      return fd;
    }
    ::close(fd);
  }
  throw ResourceError(dir.string() + ": the output directory keeps changing under kinefit; is another program writing it?");
}

bool IsBookkeeping(const fs::path& relative) {
  return relative == kLockName || relative == kManifestName;
}

// The files a manifest lists (relative paths), empty when there is none.
std::set<std::string> ManifestFiles(const fs::path& dir) {
  std::set<std::string> out;
  std::error_code ec;
  if (!fs::is_regular_file(dir / kManifestName, ec)) return out;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir / kManifestName, 64u << 20), nullptr, false);
  if (!j.is_object() || !j.contains("files") || !j["files"].is_array()) return out;
  for (const auto& f : j["files"]) {
    if (f.is_object() && f.contains("path") && f["path"].is_string()) out.insert(f["path"].get<std::string>());
  }
  return out;
}

// Top-level name of a manifest path ("trial1/frames.csv" → "trial1").
std::string TopName(const std::string& relative) { return relative.substr(0, relative.find('/')); }

std::set<std::string> TopNames(const std::set<std::string>& files) {
  std::set<std::string> out;
  for (const auto& f : files) out.insert(TopName(f));
  return out;
}

bool ExchangeDirectories(const fs::path& a, const fs::path& b) {
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return true;
  if (errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP) {
    throw ResourceError(b.string() + ": cannot move the new outputs into place: " + Errno(errno));
  }
#endif
  return false;
}

}  // namespace

std::string NewRunId() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  std::random_device rd;
  return fmt::format("{}-{}-{:04x}", stamp, ::getpid(), rd() & 0xffffu);
}

namespace {

bool IsTokenChar(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u >= '0' && u <= '9') || ((u | 0x20) >= 'a' && (u | 0x20) <= 'z') || c == '.' || c == '_';
}

bool EqualsLower(std::string_view token, std::string_view lower) {
  if (token.size() != lower.size()) return false;
  for (std::size_t k = 0; k < token.size(); ++k) {
    if ((static_cast<unsigned char>(token[k]) | 0x20) != static_cast<unsigned char>(lower[k])) return false;
  }
  return true;
}

// What the finite check reads of a file: its numbers, not its words. Skipped: lines that
// start with '#' (the CSVs' provenance line), a .mot/.sto header up to "endheader", and
// quoted strings (JSON, CSV); these hold command lines and paths, where "nan" may be a word.
struct FiniteScan {
  std::string file;
  bool sto_header = false;  // inside a .mot/.sto header (until "endheader")
  bool nan_rows = false;    // OutputSet::AllowNaNRows: rows of a time and NaN cells pass
  std::size_t line = 1;
};

bool IsNonFinite(std::string_view token) {
  return EqualsLower(token, "nan") || EqualsLower(token, "inf") || EqualsLower(token, "infinity");
}

// "0.35,NaN,NaN" or "0.35\tNaN\tNaN": a finite first cell and NaN in every other one.
bool IsNaNRow(std::string_view line) {
  std::size_t cut = line.find_first_of(",\t");
  if (cut == std::string_view::npos) return false;
  const std::optional<double> t = ParseDouble(line.substr(0, cut));
  if (!t || !std::isfinite(*t)) return false;
  while (cut != std::string_view::npos) {
    const std::size_t next = line.find_first_of(",\t", cut + 1);
    if (!EqualsLower(line.substr(cut + 1, next == std::string_view::npos ? std::string_view::npos : next - cut - 1), "nan")) {
      return false;
    }
    cut = next;
  }
  return true;
}

void RequireFiniteLine(std::string_view line, FiniteScan& s) {
  if (s.sto_header) {
    // Its name (the first line) and key=value lines; a file without "endheader" has
    // numbers from its second line on, and those hold no '='.
    if (Trim(line) == "endheader") s.sto_header = false;
    if (s.line == 1 || line.find('=') != std::string_view::npos || !s.sto_header) return;
  }
  if ((!line.empty() && line.front() == '#') || (s.nan_rows && IsNaNRow(line))) return;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size();) {
    const char c = line[i];
    if (quoted || c == '"') {
      if (quoted && c == '\\') ++i;  // an escaped character of a JSON string
      else if (c == '"') quoted = !quoted;
      ++i;
      continue;
    }
    if (!IsTokenChar(c)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < line.size() && IsTokenChar(line[j])) ++j;
    if (const std::string_view token = line.substr(i, j - i); IsNonFinite(token)) {
      throw Error(fmt::format("{}:{}: internal error: a non-finite number ('{}') was about to be written; nothing was "
                              "written and the previous outputs are unchanged (please report this as a bug)",
                              s.file, s.line, std::string(token)));
    }
    i = j;
  }
}

// Checks every whole line of `text`; returns where the unfinished last line starts.
std::size_t RequireFiniteLines(std::string_view text, FiniteScan& s, bool last_piece) {
  std::size_t begin = 0;
  for (std::size_t nl = text.find('\n'); nl != std::string_view::npos; nl = text.find('\n', begin)) {
    RequireFiniteLine(text.substr(begin, nl - begin), s);
    ++s.line;
    begin = nl + 1;
  }
  if (last_piece && begin < text.size()) {
    RequireFiniteLine(text.substr(begin), s);
    begin = text.size();
  }
  return begin;
}

struct StagedFile {
  std::uint64_t bytes = 0, hash = 0;
};

// Size and hash of a staged file, read a block at a time (outputs of long trials are large),
// with the finite check of `scan` unless it is null.
StagedFile ScanStagedFile(const fs::path& path, FiniteScan* scan) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ResourceError(path.string() + ": cannot read back a staged output");
  StagedFile out;
  out.hash = Fnv1a64("");
  std::string block(std::size_t(1) << 20, '\0'), carry;
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const std::string_view piece(block.data(), static_cast<std::size_t>(in.gcount()));
    out.bytes += piece.size();
    out.hash = Fnv1a64(piece, out.hash);
    if (!scan) continue;
    carry += piece;  // a line split by the block's end continues in the next block
    carry.erase(0, RequireFiniteLines(carry, *scan, !in));
  }
  if (in.bad()) throw ResourceError(path.string() + ": cannot read back a staged output");
  return out;
}

}  // namespace

void RequireFiniteText(std::string_view text, const std::string& file) {
  FiniteScan scan{file};
  RequireFiniteLines(text, scan, true);
}

OutputSet::OutputSet(const fs::path& dir, std::string_view command) : command_(command), run_id_(NewRunId()) {
  if (dir.empty()) throw InputError("the output directory is an empty string: give a directory, e.g. -o out");
  std::error_code ec;
  // A symbolic link to the output directory: the set replaces the directory it names.
  dir_ = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) dir_ = fs::absolute(dir);
  dir_ = dir_.lexically_normal();
  if (!dir_.has_filename()) dir_ = dir_.parent_path();  // "out/"
  if (dir_ == dir_.root_path()) throw InputError("the output directory cannot be the file-system root");
  const fs::path cwd = fs::current_path(ec).lexically_normal();
  if (const fs::path rel = cwd.lexically_relative(dir_); !ec && !rel.empty() && *rel.begin() != "..") {
    // Swapping it would leave the shell that started kinefit in a deleted directory.
    throw InputError(dir.string() + " is the current directory or holds it: kinefit replaces its output directory as a "
                     "whole; give a directory of its own, e.g. -o out");
  }
  created_dir_ = !fs::exists(fs::symlink_status(dir_, ec));
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_, ec)) {
    throw InputError::InFile(dir_.string(), "cannot use as the output directory: " +
                                                (ec ? ec.message() : std::string("it exists and is not a directory")));
  }
  lock_fd_ = AcquireLock(dir_ / kLockName, run_id_, dir_);
  try {
    // What cannot be carried over into the new set is refused now, before any work.
    const std::set<std::string> previous = TopNames(ManifestFiles(dir_));
    previous_.assign(previous.begin(), previous.end());
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (IsBookkeeping(name) || previous.count(name)) continue;
      if (!e.is_symlink() && !e.is_regular_file()) {
        throw InputError::InFile(e.path().string(),
                                 "the output directory holds this, which no kinefit run wrote: kinefit replaces its "
                                 "output directory as a whole; move it away, or write to a directory of its own");
      }
    }
    // Staging directories of runs that were killed: nobody else can own them under our lock.
    const std::string prefix = "." + dir_.filename().string() + ".kinefit-";
    for (const auto& e : fs::directory_iterator(dir_.parent_path())) {
      const std::string name = e.path().filename().string();
      if (name.rfind(prefix, 0) == 0 && name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0) {
        fs::remove_all(e.path(), ec);
      }
    }
    staging_ = dir_.parent_path() / (prefix + run_id_ + ".tmp");
    if (!fs::create_directory(staging_, ec) || ec) {
      throw InputError::InFile(dir_.string(), "cannot write beside the output directory (" + staging_.parent_path().string() +
                                                  "): " + (ec ? ec.message() : std::string("exists")) +
                                                  " (kinefit writes a new set beside it, then swaps it in)");
    }
    staging_lock_fd_ = AcquireLock(staging_ / kLockName, run_id_, staging_);
  } catch (...) {
    RemoveIfCreated();
    ::close(lock_fd_);
    throw;
  }
}

void OutputSet::RemoveIfCreated() const {
  std::error_code ec;
  if (!created_dir_ || committed_) return;
  fs::remove(dir_ / kLockName, ec);
  fs::remove(dir_, ec);  // only when empty
}

OutputSet::~OutputSet() {
  std::error_code ec;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ec);
  RemoveIfCreated();
  if (staging_lock_fd_ >= 0) ::close(staging_lock_fd_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void OutputSet::RequireNotReplaced(const fs::path& path, const std::string& option) const {
  std::error_code ec;
  if (path.empty() || !fs::exists(path, ec)) return;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  const fs::path rel = p.lexically_relative(fs::weakly_canonical(dir_, ec));
  if (rel.empty() || *rel.begin() == "..") return;
  const std::string top = rel.begin()->string();
  if (rel == "." || std::find(previous_.begin(), previous_.end(), top) != previous_.end()) {
    throw InputError(option + " " + path.string() + " is " + (rel == "." ? "the output directory" : "part of the previous outputs in " + dir_.string()) +
                     ", which this run replaces as a whole: write to another directory, or copy the input out of it first");
  }
}

fs::path OutputSet::FinalPath(const fs::path& staged) const {
  const fs::path rel = staged.lexically_relative(staging_);
  if (rel.empty() || *rel.begin() == "..") return staged;
  return dir_ / rel;
}

void OutputSet::AllowNaNRows(const fs::path& staged_file) { nan_row_files_.insert(staged_file.lexically_normal()); }

void OutputSet::Commit() {
  nlohmann::json files = nlohmann::json::array();
  std::vector<fs::directory_entry> staged(fs::recursive_directory_iterator(staging_), {});
  std::sort(staged.begin(), staged.end());
  for (const auto& e : staged) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = e.path().lexically_relative(staging_);
    if (IsBookkeeping(rel)) continue;
    const fs::path ext = e.path().extension();
    FiniteScan scan{FinalPath(e.path()).string(), ext == ".mot" || ext == ".sto", nan_row_files_.count(e.path().lexically_normal()) > 0};
    const StagedFile f = ScanStagedFile(e.path(), ext == ".html" ? nullptr : &scan);
    files.push_back({{"path", rel.generic_string()}, {"bytes", f.bytes}, {"fnv1a64", fmt::format("{:016x}", f.hash)}});
  }
  // Files a person put beside the outputs survive; the previous run's own files do not.
  const std::set<std::string> previous = TopNames(ManifestFiles(dir_));
  for (const auto& e : fs::directory_iterator(dir_)) {
    const std::string name = e.path().filename().string();
    const fs::path target = staging_ / name;
    std::error_code ec;
    if (IsBookkeeping(name) || previous.count(name) || fs::exists(fs::symlink_status(target))) continue;
    if (e.is_symlink()) fs::copy_symlink(e.path(), target, ec);
    else if (::link(e.path().c_str(), target.c_str()) != 0) fs::copy_file(e.path(), target, ec);
    if (ec) throw ResourceError(e.path().string() + ": cannot carry over into the new output set: " + ec.message());
  }
  const nlohmann::json manifest = {{"kinefit_manifest", 1}, {"run_id", run_id_}, {"command", command_}, {"files", files}};
  WriteFileAtomic(staging_ / kManifestName, manifest.dump(2) + "\n");
  if (!ExchangeDirectories(staging_, dir_)) {
    // File systems without RENAME_EXCHANGE: two renames; between them the previous set
    // is under the staging name (docs/reliability.md).
    const fs::path old = staging_.string() + ".old";
    if (::rename(dir_.c_str(), old.c_str()) != 0 || ::rename(staging_.c_str(), dir_.c_str()) != 0) {
      throw ResourceError(dir_.string() + ": cannot move the new outputs into place: " + Errno(errno));
    }
    std::error_code ec;
    fs::rename(old, staging_, ec);
  }
  committed_ = true;
  // The swap itself on disk (a power loss after it must not bring the previous set back).
  if (const int parent = ::open(dir_.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); parent >= 0) {
    ::fsync(parent);
    ::close(parent);
  }
  std::error_code ec;
  fs::remove_all(staging_, ec);  // now the previous set
}

void AddToOutputSet(const fs::path& dir, const fs::path& file, const std::function<void()>& write) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / kManifestName, ec)) {
    write();
    return;
  }
  const int fd = AcquireLock(dir / kLockName, "adding " + file.filename().string(), dir);
  try {
    write();
    const std::string rel = fs::absolute(file).lexically_normal().lexically_relative(fs::absolute(dir).lexically_normal()).generic_string();
    nlohmann::json m = nlohmann::json::parse(ReadFile(dir / kManifestName, 64u << 20), nullptr, false);
    if (!rel.empty() && rel.rfind("..", 0) != 0 && m.is_object() && m.contains("files") && m["files"].is_array()) {
      const std::string text = ReadFile(file);
      nlohmann::json files = nlohmann::json::array();
      for (const auto& f : m["files"]) {
        if (!(f.is_object() && f.value("path", "") == rel)) files.push_back(f);
      }
      files.push_back({{"path", rel}, {"bytes", text.size()}, {"fnv1a64", fmt::format("{:016x}", Fnv1a64(text))}});
      m["files"] = files;
      WriteFileAtomic(dir / kManifestName, m.dump(2) + "\n");
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

void RequireWritableFile(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  if (path.empty()) throw InputError("the output file is an empty string (give a file name)");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    throw InputError::InFile(path.string(), std::string(S_ISDIR(st.st_mode) ? "is a directory" : "is not a regular file") + ", not a file kinefit can write (give a file name)");
  }
  fs::path dir = fs::absolute(path).parent_path();
  std::error_code ec;
  while (!fs::exists(dir, ec) && dir.has_relative_path()) dir = dir.parent_path();
  std::random_device rd;
  const fs::path probe = dir / (".kinefit-probe-" + std::to_string(::getpid()) + "-" + std::to_string(rd() % 1000000));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw InputError::InFile(path.string(), "cannot write into " + dir.string() + ": " + std::strerror(err) + " (choose a writable output location)");
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace kinefit
