// Internal helpers shared by the line-oriented readers (sto, trc, opensense). Not part
// of the public API: include only from src/kinefit/io/*.cc.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kinefit::io::internal {

// Splits a text file into lines: accepts LF, CRLF and lone CR, drops a UTF-8 byte-order
// mark. Line i of the result is line i+1 of the file (for error messages).
std::vector<std::string_view> SplitLines(std::string_view text);

// True when the line holds only whitespace.
bool IsBlank(std::string_view line);

// Case-insensitive ASCII comparison.
bool EqualsIgnoreCase(std::string_view a, std::string_view b);

// Quotes a token for an error message, shortened so a megabyte-long garbage cell does not
// make a megabyte-long message.
std::string Quote(std::string_view token);

// Parses a whole token as a base-10 integer ("42", "  7 "); also accepts integral
// decimals ("42.0", as some writers emit counts). nullopt otherwise or out of int64 range.
std::optional<int64_t> ParseInteger(std::string_view token);

// "label 'A' appears more than once; <consequence>" for the repeated names (at most a few
// named, the rest counted), or nullopt when all are distinct. Linear time.
std::optional<std::string> DuplicateWarning(const std::vector<std::string>& names, std::string_view what,
                                            std::string_view consequence);

// Rejects a label that a tab-separated writer could not write back.
void CheckWritableLabel(std::string_view label, std::string_view what);

}  // namespace kinefit::io::internal
