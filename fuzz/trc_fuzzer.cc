// libFuzzer target: ParseTrc must either return a consistent MarkerTable or throw
// InputError; a table it returns and FormatTrc agrees to write must read back.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "kinefit/common/error.h"
#include "kinefit/io/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using kinefit::InputError;
  using namespace kinefit::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  MarkerTable t;
  try {
    t = ParseTrc(text, "fuzz.trc");
  } catch (const InputError&) {
    return 0;
  }
  KINEFIT_FUZZ_CHECK(t.xyz_m.rows() == t.num_frames());
  KINEFIT_FUZZ_CHECK(t.xyz_m.cols() == 3 * t.num_markers());
  KINEFIT_FUZZ_CHECK(t.frame_numbers.size() == t.time_s.size());

  std::string again;
  try {
    again = FormatTrc(t, "mm");
  } catch (const InputError&) {
    return 0;  // e.g. no DataRate
  }
  const MarkerTable u = ParseTrc(again, "again.trc");  // throwing here is a bug
  KINEFIT_FUZZ_CHECK(u.num_frames() == t.num_frames());
  KINEFIT_FUZZ_CHECK(u.marker_names == t.marker_names);
  KINEFIT_FUZZ_CHECK(u.frame_numbers == t.frame_numbers);
  return 0;
}
