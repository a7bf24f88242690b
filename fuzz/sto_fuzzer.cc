// libFuzzer target: ParseSto and ParseOpenSenseQuaternions must either return a
// consistent table or throw InputError; what they return and the writers agree to write
// must read back.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "kinefit/common/error.h"
#include "kinefit/io/opensense.h"
#include "kinefit/io/sto.h"

namespace {

using kinefit::InputError;
using namespace kinefit::io;

// Runs f(), turning an InputError into nullopt: only for the calls allowed to refuse.
template <typename F>
auto Refusable(F f) -> std::optional<decltype(f())> {
  try {
    return f();
  } catch (const InputError&) {
    return std::nullopt;
  }
}

void CheckNumeric(std::string_view text) {
  const auto t = Refusable([&] { return ParseSto(text, "fuzz.sto"); });
  if (!t) return;
  KINEFIT_FUZZ_CHECK(t->values.rows() == static_cast<Eigen::Index>(t->time_s.size()));
  KINEFIT_FUZZ_CHECK(t->values.cols() == static_cast<Eigen::Index>(t->labels.size()));
  const auto again = Refusable([&] { return FormatSto(*t); });
  if (!again) return;
  const NumericTable u = ParseSto(*again, "again.sto");  // throwing here is a bug
  KINEFIT_FUZZ_CHECK(u.labels == t->labels);
  KINEFIT_FUZZ_CHECK(u.time_s.size() == t->time_s.size());
}

void CheckQuaternions(std::string_view text) {
  const auto t = Refusable([&] { return ParseOpenSenseQuaternions(text, "fuzz.sto"); });
  if (!t) return;
  KINEFIT_FUZZ_CHECK(t->q.size() == t->time_s.size() * t->labels.size());
  const auto again = Refusable([&] { return FormatOpenSenseQuaternions(*t); });
  if (!again) return;
  const OrientationTable u = ParseOpenSenseQuaternions(*again, "again.sto");  // throwing here is a bug
  KINEFIT_FUZZ_CHECK(u.labels == t->labels);
  KINEFIT_FUZZ_CHECK(u.q.size() == t->q.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  CheckNumeric(text);
  CheckQuaternions(text);
  return 0;
}
