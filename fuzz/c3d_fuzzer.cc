// libFuzzer target: ParseC3d must either return a consistent C3dFile or throw
// InputError; a file it returns and FormatC3d agrees to write must read back. Its force
// plates, OpenSim tables and summary must likewise be consistent or an InputError.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "kinefit/common/error.h"
#include "kinefit/io/c3d.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/io/opensim_export.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using kinefit::InputError;
  using namespace kinefit::io;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  C3dFile f;
  try {
    f = ParseC3d(bytes, "fuzz.c3d");
  } catch (const InputError&) {
    return 0;
  }
  const auto n = static_cast<Eigen::Index>(f.point_labels.size());
  KINEFIT_FUZZ_CHECK(f.points_m.cols() == 3 * n);
  KINEFIT_FUZZ_CHECK(f.residuals.rows() == f.points_m.rows() && f.residuals.cols() == n);
  KINEFIT_FUZZ_CHECK(f.camera_masks.rows() == f.points_m.rows() && f.camera_masks.cols() == n);
  KINEFIT_FUZZ_CHECK(f.point_descriptions.size() == f.point_labels.size());
  KINEFIT_FUZZ_CHECK(static_cast<std::size_t>(f.analog.cols()) == f.analog_labels.size());
  KINEFIT_FUZZ_CHECK(f.analog.rows() == f.points_m.rows() * f.analog_samples_per_frame);

  (void)DescribeC3d(f);
  try {
    for (const ForcePlate& plate : ReadForcePlates(f)) {
      const PlateWrenches w = ComputeWrenches(f, plate);
      KINEFIT_FUZZ_CHECK(w.force_N.rows() == f.analog.rows() && w.cop_m.rows() == f.analog.rows());
    }
    (void)FormatSto(GrfTable(f, GrfPoint::kCentreOfPressure));
  } catch (const InputError&) {
  }
  try {
    (void)FormatSto(AnalogTable(f));
  } catch (const InputError&) {
  }
  (void)FormatEventsCsv(f);

  std::string again;
  try {
    again = FormatC3d(f);
  } catch (const InputError&) {
    return 0;  // e.g. no frame rate: nothing a C3D could hold
  }
  const C3dFile g = ParseC3d(again, "again.c3d");  // throwing here is a bug: std::terminate
  KINEFIT_FUZZ_CHECK(g.num_frames() == f.num_frames());
  KINEFIT_FUZZ_CHECK(g.point_labels == f.point_labels);
  KINEFIT_FUZZ_CHECK(g.analog.cols() == f.analog.cols() && g.analog.rows() == f.analog.rows());
  KINEFIT_FUZZ_CHECK(g.events.size() == f.events.size());
  return 0;
}
