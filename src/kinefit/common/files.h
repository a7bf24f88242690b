// File helpers shared by every reader and writer.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace kinefit {

// Writes `content` to `path` atomically: into a temporary file in the same directory,
// then renamed over `path`, so a crash or an error never leaves a half-written output.
// Creates missing parent directories. Throws InputError naming the path on failure.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

// Reads a whole file. Throws InputError("FILE: cannot open ...") when it cannot, and
// refuses files larger than `max_bytes` (bounded memory on absurd inputs).
// Anything but a regular file (a FIFO, a device) is refused before it is opened: reading
// one could block forever.
std::string ReadFile(const std::filesystem::path& path, std::size_t max_bytes = std::size_t(1) << 31);
// The first `head_bytes` of a file (fewer if it is shorter), with ReadFile's checks: lets
// a reader reject a file by its header before reading all of it.
std::string ReadFileHead(const std::filesystem::path& path, std::size_t head_bytes,
                         std::size_t max_bytes = std::size_t(1) << 31);

}  // namespace kinefit
