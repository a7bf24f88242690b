#include "kinefit/io/lines.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <unordered_set>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"

namespace kinefit::io::internal {

std::vector<std::string_view> SplitLines(std::string_view text) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n' || text[i] == '\r') {
      lines.push_back(text.substr(start, i - start));
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      start = i + 1;
    }
  }
  if (start < text.size()) lines.push_back(text.substr(start));
  return lines;
}

bool IsBlank(std::string_view line) {
  for (char c : line) {
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string Quote(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    // Keep messages printable whatever the file holds.
    if (c < 0x20 || c == 0x7F) {
      static const char* kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

std::optional<int64_t> ParseInteger(std::string_view token) {
  token = Trim(token);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return std::nullopt;
  int64_t value = 0;
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc() && ptr == token.data() + token.size()) return value;
  const std::optional<double> d = ParseDouble(token);
  if (!d || !std::isfinite(*d) || std::floor(*d) != *d || std::fabs(*d) > 9.0e18) return std::nullopt;
  return static_cast<int64_t>(*d);
}

std::optional<std::string> DuplicateWarning(const std::vector<std::string>& names, std::string_view what,
                                            std::string_view consequence) {
  constexpr std::size_t kNamed = 5;
  std::unordered_set<std::string_view> seen, reported;
  std::vector<std::string_view> repeated;
  for (const auto& n : names) {
    if (!seen.insert(n).second && reported.insert(n).second) repeated.push_back(n);
  }
  if (repeated.empty()) return std::nullopt;
  std::string list;
  for (std::size_t i = 0; i < repeated.size() && i < kNamed; ++i) list += (i ? ", " : "") + Quote(repeated[i]);
  if (repeated.size() > kNamed) list += " and " + std::to_string(repeated.size() - kNamed) + " more";
  return std::string(what) + " " + list + (repeated.size() == 1 ? " appears" : " appear") +
         " more than once; " + std::string(consequence);
}

void CheckWritableLabel(std::string_view label, std::string_view what) {
  if (label.empty()) throw InputError(std::string(what) + ": empty label cannot be written");
  for (char c : label) {
    if (c == '\t' || c == '\n' || c == '\r') {
      throw InputError(std::string(what) + ": label " + Quote(label) +
                       " contains a tab or line break and cannot be written");
    }
  }
}

}  // namespace kinefit::io::internal
