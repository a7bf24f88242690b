// Small text utilities for the line-oriented readers.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit {

// Parses a whole token as a double ("1.5", "-2e-3"). Returns nullopt for anything else,
// including trailing garbage. "nan"/"inf" parse; callers decide whether they allow them.
std::optional<double> ParseDouble(std::string_view token);

// Splits on any run of the given delimiter characters (empty fields are dropped).
std::vector<std::string_view> SplitAny(std::string_view line, std::string_view delimiters);

// Splits on each single delimiter character, keeping empty fields ("a\t\tb" → 3 fields).
std::vector<std::string_view> SplitEach(std::string_view line, char delimiter);

std::string_view Trim(std::string_view s);

// Names from `candidates` closest to `name` (edit distance), best first, at most `max`.
// Used in "unknown X; did you mean ...?" messages.
std::vector<std::string> CloseMatches(std::string_view name, const std::vector<std::string>& candidates,
                                      std::size_t max = 3);

// "a, b, c"
std::string Join(const std::vector<std::string>& items, std::string_view separator = ", ");

}  // namespace kinefit
