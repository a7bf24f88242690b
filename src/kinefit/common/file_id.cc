#include "kinefit/common/file_id.h"

#include <fmt/format.h>

#include <fstream>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"

namespace kinefit {

std::string LastName(const std::filesystem::path& path) {
  std::filesystem::path p = path;
  while (!p.has_filename() && p.has_relative_path()) p = p.parent_path();
  return p.filename().string();
}

std::uint64_t Fnv1a64(std::string_view data, std::uint64_t h) {
  for (const unsigned char c : data) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::uint64_t Fnv1a64(std::string_view data) { return Fnv1a64(data, 1469598103934665603ull); }

std::string HashFile(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::path file = std::filesystem::is_directory(path, ec) ? path / "measurements.tsv" : path;
  // A block at a time: a streamed input (a long TRC) may be larger than ReadFile's limit.
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file, ec)) return fmt::format("fnv1a64:{:016x}", Fnv1a64(ReadFile(file)));  // its message
  std::uint64_t h = Fnv1a64("");
  std::string block(std::size_t(1) << 20, '\0');
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    h = Fnv1a64(std::string_view(block.data(), static_cast<std::size_t>(in.gcount())), h);
  }
  if (in.bad()) throw ResourceError(file.string() + ": read error");
  return fmt::format("fnv1a64:{:016x}", h);
}

}  // namespace kinefit
