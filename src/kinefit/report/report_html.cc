// The page: the embedded template (report/web/, built and embedded at build time) with
// the report's JSON inlined, and writing it.
#include "kinefit/report/report.h"

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"

namespace kinefit {

namespace {
// The template holds this once, inside <script type="application/json">; build.mjs checks.
constexpr std::string_view kDataPlaceholder = "@@KINEFIT_REPORT_DATA@@";
}  // namespace

std::string RenderReportHtml(const nlohmann::json& data) {
  const std::string_view page = ReportTemplate();
  const std::size_t at = page.find(kDataPlaceholder);
  if (at == std::string_view::npos) throw Error("the embedded report template has no data placeholder (a broken build)");
  // Invalid UTF-8 in a file name must not make the report fail; it becomes U+FFFD.
  const std::string text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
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

ReportResult WriteReport(const ReportInput& input) {
  ReportResult r;
  const nlohmann::json data = BuildReportData(input);
  for (const auto& n : data["notes"]) r.notes.push_back(n.get<std::string>());
  const std::string html = RenderReportHtml(data);
  r.path = input.out.empty() ? input.dir / "report.html" : input.out;
  WriteFileAtomic(r.path, html);
  r.bytes = html.size();
  return r;
}

}  // namespace kinefit
