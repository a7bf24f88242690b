// What names and identifies an input in messages and provenance: a path's last name, and
// a small content hash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace kinefit {

// The last name of a path, trailing slashes ignored: "hips/" → "hips", "a/b.trc" → "b.trc".
std::string LastName(const std::filesystem::path& path);

// FNV-1a, 64 bit: a small content hash that ties files to a run (manifests, provenance).
std::uint64_t Fnv1a64(std::string_view data);
// The same over pieces: Fnv1a64(b, Fnv1a64(a)) == Fnv1a64(a + b).
std::uint64_t Fnv1a64(std::string_view data, std::uint64_t previous);
// "fnv1a64:<16 hex digits>" of a file's content; of DIR/measurements.tsv for a directory.
std::string HashFile(const std::filesystem::path& path);

}  // namespace kinefit
