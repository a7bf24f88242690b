// A command's outputs as one set (docs/reliability.md). The set is written into a fresh
// staging directory beside the output directory and swapped into place by one atomic
// rename (renameat2 RENAME_EXCHANGE), so the output directory holds either the whole
// previous set or the whole new one: never a mix, never a half-written file, never a
// stale file of an earlier run beside new ones. A lock (OUT/.kinefit.lock) makes a second
// run into the same directory fail at once; manifest.json, written last, names the run
// (run id) and every file of the set with its size and hash.
#pragma once

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit {

// Names of the set's bookkeeping files inside the output directory.
inline constexpr const char* kManifestName = "manifest.json";
inline constexpr const char* kLockName = ".kinefit.lock";

class OutputSet {
 public:
  // Locks `dir` (creating it) and creates the staging directory: everything that can
  // fail about the location fails here, before any work. Throws InputError for an empty
  // or unwritable path, ResourceError when another run holds the lock.
  OutputSet(const std::filesystem::path& dir, std::string_view command);
  // Without Commit(): removes the staging directory (and the output directory when this
  // run created it); the previous set stays.
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  const std::filesystem::path& staging() const { return staging_; }  // write every output under here
  const std::string& run_id() const { return run_id_; }
  // The path a file written under staging() will have after Commit().
  std::filesystem::path FinalPath(const std::filesystem::path& staged) const;

  // Throws InputError, before any work, when the input `path` is the output directory
  // or part of its previous set, which Commit() replaces (e.g. -o DIR with --model
  // DIR/subject.yaml). Empty paths and built-in names (no such file) pass.
  void RequireNotReplaced(const std::filesystem::path& path, const std::string& option) const;

  // Lets the staged file (a path under staging()) hold rows whose every cell but the first
  // (a finite time) is NaN: the frames without a result of `ik --fill nan`. Any other
  // non-finite number in it is still refused.
  void AllowNaNRows(const std::filesystem::path& staged_file);

  // Refuses non-finite numbers in the staged text files (numbers only: '#' comment lines,
  // .mot/.sto headers and quoted strings are words), carries over files of dir()
  // that no kinefit run wrote, writes the manifest, and swaps the set into place.
  void Commit();

 private:
  void RemoveIfCreated() const;
  std::filesystem::path dir_, staging_;
  std::string command_, run_id_;
  std::vector<std::string> previous_;  // top-level names of the previous set
  std::set<std::filesystem::path> nan_row_files_;  // AllowNaNRows
  int lock_fd_ = -1, staging_lock_fd_ = -1;
  bool committed_ = false, created_dir_ = false;  // created: removed again when nothing was committed
};

// Writes one more file into a committed set (`kinefit report DIR`): under the set's lock,
// `write` writes `file` (inside `dir`, atomically), then the manifest is rewritten to list
// it. For a directory without a manifest it just calls `write`.
void AddToOutputSet(const std::filesystem::path& dir, const std::filesystem::path& file, const std::function<void()>& write);

// Throws (naming file and line) when `text` holds a nan or inf token outside quoted
// strings and '#' comment lines: the last check before an output file is committed.
void RequireFiniteText(std::string_view text, const std::string& file);

// Throws InputError, before any work, unless a single output file (`calibrate -o`) can be
// written at `path`: not empty, not a directory or a special file, and its directory (or
// the nearest existing ancestor, for directories still to be created) takes a new file
// (probed by creating and removing one, so read-only mounts and /proc fail too).
void RequireWritableFile(const std::filesystem::path& path);

// "20261218T073012Z-12345-9f3a": unique per run, sortable by time.
std::string NewRunId();

}  // namespace kinefit
