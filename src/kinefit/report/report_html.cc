// The page: the embedded template (report/web/, built and embedded at build time) with
// the report's JSON inlined, its numeric arrays packed, and writing it.
#include "kinefit/report/report.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"

namespace kinefit {

namespace {
// The template holds this once, inside <script type="application/json">; build.mjs checks.
constexpr std::string_view kDataPlaceholder = "@@KINEFIT_REPORT_DATA@@";

// --- Packed numeric arrays (docs/report.md, "The embedded data") ----------------------
// Long arrays of numbers are the bulk of a report (~200 values per frame). Each becomes
// {"$packed": [first, count, stride, exponent, order]}: its values times 10^exponent are
// integers (the smallest exponent that gives every value back exactly), stored column by
// column (`stride` interleaved columns: x y z per frame) as differences of the given
// order (1: from the previous value; 2: from the previous difference, for smooth
// curves), zigzag-coded plus one (0 is null; nulls leave the state as it was). All
// arrays share one stream of uint32 whose four byte planes are gzip-compressed and
// base85-coded: smooth motion makes small differences, whose high bytes are zeros that
// compress to almost nothing.
constexpr std::size_t kPackMinValues = 32;
constexpr int kMaxExponent = 9;
constexpr double kPow10[kMaxExponent + 1] = {1, 10, 100, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};

struct PackStream {
  std::size_t frames = 0;         // length of time_s: arrays of frames*k values have stride k
  std::size_t motion_frames = 0;  // frames of the 3D view's motion (every frame_step-th)
  std::vector<uint32_t> codes;  // the shared stream
};

// The smallest exponent that represents every value of `a` exactly, or -1.
int ExactExponent(const nlohmann::json& a) {
  for (int k = 0; k <= kMaxExponent; ++k) {
    bool exact = true;
    for (const auto& v : a) {
      if (v.is_null()) continue;
      const double x = v.get<double>();
      const double q = std::round(x * kPow10[k]);
      if (std::abs(q) > 9e15 || q / kPow10[k] != x) {
        exact = false;
        break;
      }
    }
    if (exact) return k;
  }
  return -1;
}

bool PackableArray(const nlohmann::json& a) {
  if (!a.is_array() || a.size() < kPackMinValues) return false;
  bool any = false;
  for (const auto& v : a) {
    if (v.is_number()) any = true;
    else if (!v.is_null()) return false;
  }
  return any;
}

// The differences of `order` of `a` (as integers times 10^exponent), column by column;
// NaN marks a null. Their bits (log2) estimate what they cost compressed.
std::vector<double> Differences(const nlohmann::json& a, std::size_t stride, int exponent, int order, double* bits) {
  const std::size_t n = a.size();
  std::vector<double> out;
  out.reserve(n);
  *bits = 0.0;
  for (std::size_t c = 0; c < stride; ++c) {
    double prev = 0.0, prev_delta = 0.0;
    for (std::size_t i = c; i < n; i += stride) {
      if (a[i].is_null()) {
        out.push_back(NAN);
        continue;
      }
      const double q = std::round(a[i].get<double>() * kPow10[exponent]);
      const double delta = q - prev;
      const double d = order == 1 ? delta : delta - prev_delta;
      out.push_back(d);
      *bits += std::log2(1.0 + std::abs(d));
      prev = q;
      prev_delta = delta;
    }
  }
  return out;
}

// Appends `a` to the stream with the cheaper order; -1 (stream unchanged) when a
// difference is too large for 32 bits.
int AppendPacked(const nlohmann::json& a, std::size_t stride, int exponent, PackStream& s) {
  double bits1 = 0.0, bits2 = 0.0;
  std::vector<double> d1 = Differences(a, stride, exponent, 1, &bits1);
  std::vector<double> d2 = Differences(a, stride, exponent, 2, &bits2);
  const int order = bits2 < 0.9 * bits1 ? 2 : 1;
  const std::vector<double>& d = order == 1 ? d1 : d2;
  for (double x : d) {
    if (std::isfinite(x) && std::abs(x) >= 2147483647.0) return -1;
  }
  for (double x : d) {
    if (!std::isfinite(x)) {
      s.codes.push_back(0);
      continue;
    }
    const auto di = static_cast<int64_t>(x);
    const auto zigzag = static_cast<uint64_t>(di < 0 ? -2 * di - 1 : 2 * di);
    s.codes.push_back(static_cast<uint32_t>(zigzag + 1));
  }
  return order;
}

// A long array of objects with the same keys and only numbers or nulls (a long walk's
// gait cycles) is stored by columns, {"$rows": {key: column}}, and its columns packed.
bool RowsOfNumbers(const nlohmann::json& a) {
  if (!a.is_array() || a.size() < kPackMinValues || !a[0].is_object() || a[0].empty()) return false;
  for (const auto& row : a) {
    if (!row.is_object() || row.size() != a[0].size()) return false;
    for (const auto& [key, v] : row.items()) {
      if (!a[0].contains(key) || !(v.is_number() || v.is_null())) return false;
    }
  }
  return true;
}

void PackArrays(nlohmann::json& j, PackStream& s) {
  if (RowsOfNumbers(j)) {
    nlohmann::json columns = nlohmann::json::object();
    for (const auto& [key, v] : j[0].items()) {
      nlohmann::json column = nlohmann::json::array();
      for (const auto& row : j) column.push_back(row[key]);
      columns[key] = std::move(column);
    }
    j = nlohmann::json{{"$rows", std::move(columns)}};
  }
  if (PackableArray(j)) {
    std::size_t stride = 1;
    for (const std::size_t n : {s.frames, s.motion_frames}) {
      if (n > 0 && j.size() % n == 0) {
        stride = j.size() / n;
        break;
      }
    }
    const int exponent = ExactExponent(j);
    const std::size_t first = s.codes.size();
    const int order = exponent >= 0 ? AppendPacked(j, stride, exponent, s) : -1;
    if (order > 0) j = nlohmann::json{{"$packed", {first, j.size(), stride, exponent, order}}};
    return;
  }
  if (j.is_array() || j.is_object()) {
    for (auto& v : j) PackArrays(v, s);
  }
}

std::string Gzip(const std::string& bytes) {
  z_stream z{};
  // 15 + 16: a gzip header, which the browser's DecompressionStream("gzip") reads.
  if (deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw Error("zlib: deflateInit2 failed");
  std::string out(deflateBound(&z, bytes.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error("zlib: deflate did not finish");
  return out;
}

// Base 85 (5 characters per 4 bytes, big-endian; the last group zero-padded): 25 % over
// the bytes where base 64 takes 33 %. The digits are the printable ASCII characters from
// '!' on without '"', '\\' and '<' (which JSON or the page's inlining would escape).
std::string Base85(const std::string& bytes) {
  std::string digits;
  for (char c = '!'; digits.size() < 85; ++c) {
    if (c != '"' && c != '\\' && c != '<') digits.push_back(c);
  }
  std::string out;
  out.reserve((bytes.size() + 3) / 4 * 5);
  for (std::size_t i = 0; i < bytes.size(); i += 4) {
    uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | (i + k < bytes.size() ? static_cast<uint8_t>(bytes[i + k]) : 0u);
    char group[5];
    for (int k = 4; k >= 0; --k) {
      group[k] = digits[v % 85];
      v /= 85;
    }
    out.append(group, 5);
  }
  return out;
}
}  // namespace

nlohmann::json PackReportData(nlohmann::json data) {
  PackStream s;
  if (data.contains("time_s") && data["time_s"].is_array()) s.frames = data["time_s"].size();
  if (s.frames > 0 && data.contains("motion") && data["motion"].contains("frame_step")) {
    const auto step = data["motion"]["frame_step"].get<std::size_t>();
    if (step > 1) s.motion_frames = (s.frames + step - 1) / step;
  }
  PackArrays(data, s);
  if (s.codes.empty()) return data;
  const std::size_t n = s.codes.size();
  std::string planes(4 * n, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < 4; ++b) planes[b * n + i] = static_cast<char>((s.codes[i] >> (8 * b)) & 0xff);
  }
  const std::string gz = Gzip(planes);
  data["$packed_stream"] = {{"values", n}, {"gzip_bytes", gz.size()}, {"gzip_base85", Base85(gz)}};
  return data;
}

namespace {
// The page with `packed` (PackReportData's result) inlined.
std::string InlineIntoTemplate(const nlohmann::json& packed) {
  const std::string_view page = ReportTemplate();
  const std::size_t at = page.find(kDataPlaceholder);
  if (at == std::string_view::npos) throw Error("the embedded report template has no data placeholder (a broken build)");
  // Invalid UTF-8 in a file name must not make the report fail; it becomes U+FFFD.
  const std::string text = packed.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string html;
  html.reserve(page.size() + text.size() + text.size() / 64);
  html.append(page.substr(0, at));
  // '<' occurs only inside JSON strings, where \u003c means the same; so "</script>" or
  // "<!--" in a sensor or file name cannot end the script element early.
  for (char c : text) {
    if (c == '<') html.append("\\u003c");
    else html.push_back(c);
  }
  html.append(page.substr(at + kDataPlaceholder.size()));
  return html;
}
}  // namespace

std::string RenderReportHtml(const nlohmann::json& data) { return InlineIntoTemplate(PackReportData(data)); }

std::vector<std::string> ReportParts(const nlohmann::json& data) {
  std::vector<std::string> parts;
  auto any_of = [](const nlohmann::json& a) { return a.is_array() && std::any_of(a.begin(), a.end(), [](const auto& v) { return !v.is_null(); }); };
  const nlohmann::json& motion = data.value("motion", nlohmann::json::object());
  if (any_of(motion.value("measured_sensors", nlohmann::json())) || any_of(motion.value("measured_sensor_quats", nlohmann::json()))) {
    parts.emplace_back("measured sensors");
  }
  if (any_of(motion.value("raw_measured_sensors", nlohmann::json()))) parts.emplace_back("raw (unfiltered) markers");
  if (data.contains("angles") && data["angles"].contains("reference")) parts.emplace_back("a reference motion");
  if (data.contains("gait")) parts.emplace_back("gait cycles");
  if (data.contains("normal")) parts.emplace_back("a normative band");
  if (data.contains("calibration")) parts.emplace_back("a calibration");
  return parts;
}

namespace {
// The parts an existing report shows (its inlined data); none when it is not a report.
std::vector<std::string> ExistingReportParts(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  const std::string html = ReadFile(path);
  constexpr std::string_view kOpen = "<script id=\"kinefit-data\" type=\"application/json\">";
  const std::size_t at = html.find(kOpen), end = at == std::string::npos ? at : html.find("</script>", at);
  if (end == std::string::npos) return {};
  const auto data = nlohmann::json::parse(html.begin() + static_cast<std::ptrdiff_t>(at + kOpen.size()),
                                          html.begin() + static_cast<std::ptrdiff_t>(end), nullptr, false);
  return data.is_object() ? ReportParts(data) : std::vector<std::string>{};
}
}  // namespace

ReportResult WriteReport(const ReportInput& input) {
  ReportResult r;
  nlohmann::json data = BuildReportData(input);
  for (const auto& n : data["notes"]) r.notes.push_back(n.get<std::string>());
  r.path = input.out.empty() ? input.dir / "report.html" : input.out;
  if (input.keep_better_report) {
    const std::vector<std::string> now = ReportParts(data);
    std::vector<std::string> lost;
    for (const std::string& p : ExistingReportParts(r.path)) {
      if (std::find(now.begin(), now.end(), p) == now.end()) lost.push_back(p);
    }
    if (!lost.empty()) {
      throw InputError(r.path.string() + " was kept: it shows " + Join(lost) + ", which this report could not (" +
                       (r.notes.empty() ? std::string("see above") : Join(r.notes, "; ")) +
                       "); give what it needs (--data, --reference, ...), another -o, or --force to replace it");
    }
  }
  // Packed in place: a long trial's unpacked JSON is the largest thing the report holds.
  const std::string html = InlineIntoTemplate(PackReportData(std::move(data)));
  WriteFileAtomic(r.path, html);
  r.bytes = html.size();
  return r;
}

}  // namespace kinefit
