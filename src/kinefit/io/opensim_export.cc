#include "kinefit/io/opensim_export.h"

#include <fmt/format.h>

#include <cmath>
#include <iterator>

#include "kinefit/common/error.h"

namespace kinefit::io {

namespace {

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string XmlText(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::vector<double> AnalogTimes(const C3dFile& file) {
  if (!(file.analog_rate_hz > 0) || !std::isfinite(file.analog_rate_hz) || !(file.point_rate_hz > 0)) {
    throw InputError(fmt::format("C3D analog rate is {} Hz (frame rate {} Hz): analog sample times are undefined",
                                 file.analog_rate_hz, file.point_rate_hz));
  }
  const double start_s = (static_cast<double>(file.first_frame) - 1.0) / file.point_rate_hz;
  std::vector<double> t(static_cast<std::size_t>(file.analog.rows()));
  for (std::size_t s = 0; s < t.size(); ++s) t[s] = start_s + static_cast<double>(s) / file.analog_rate_hz;
  return t;
}

NumericTable AnalogTable(const C3dFile& file) {
  if (file.analog.cols() == 0) throw InputError("the C3D file holds no analog channels");
  NumericTable t;
  t.name = "analog";
  t.header = {{"version", "1"}, {"DataRate", fmt::format("{:.12g}", file.analog_rate_hz)}, {"DataType", "double"}};
  t.labels = file.analog_labels;
  t.time_s = AnalogTimes(file);
  t.values = file.analog;
  return t;
}

NumericTable GrfTable(const C3dFile& file, GrfPoint point, std::vector<std::string>* warnings) {
  const std::vector<ForcePlate> plates = ReadForcePlates(file);
  if (plates.empty()) throw InputError("the C3D file has no force plates (FORCE_PLATFORM:USED is 0 or absent)");
  NumericTable t;
  t.name = "ground_reaction_forces";
  t.header = {{"version", "1"}, {"DataRate", fmt::format("{:.12g}", file.analog_rate_hz)}};
  t.comments = {"Units are S.I. units (second, meters, Newtons, ...)"};
  t.time_s = AnalogTimes(file);
  t.values.resize(file.analog.rows(), static_cast<Eigen::Index>(9 * plates.size()));
  for (std::size_t i = 0; i < plates.size(); ++i) {
    const PlateWrenches w = ComputeWrenches(file, plates[i]);
    const bool at_cop = point == GrfPoint::kCentreOfPressure;
    if (at_cop && w.cop_at_centre > 0 && warnings != nullptr) {
      warnings->push_back(fmt::format("plate {}: no vertical force in {} of {} samples; the COP is the plate centre there",
                                      i + 1, w.cop_at_centre, file.analog.rows()));
    }
    const auto col = static_cast<Eigen::Index>(9 * i);
    t.values.middleCols(col, 3) = w.force_N;
    if (at_cop) {
      t.values.middleCols(col + 3, 3) = w.cop_m;
      t.values.middleCols(col + 6, 3) = w.free_moment_Nm;
    } else {
      t.values.middleCols(col + 3, 3) = plates[i].centre_m.transpose().replicate(file.analog.rows(), 1);
      t.values.middleCols(col + 6, 3) = w.moment_centre_Nm;
    }
    for (const char* prefix : {"ground_force_{}_v{}", "ground_force_{}_p{}", "ground_torque_{}_{}"}) {
      for (const char* axis : {"x", "y", "z"}) t.labels.push_back(fmt::format(fmt::runtime(prefix), i + 1, axis));
    }
  }
  return t;
}

std::string FormatExternalLoads(const std::string& name, std::size_t plates, const std::string& datafile) {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n";
  fmt::format_to(std::back_inserter(out), "  <ExternalLoads name=\"{}\">\n    <objects>\n", XmlText(name));
  for (std::size_t i = 1; i <= plates; ++i) {
    fmt::format_to(std::back_inserter(out),
                   "      <!-- Set applied_to_body to the body that stands on plate {0} (e.g. calcn_r). -->\n"
                   "      <ExternalForce name=\"plate{0}\">\n"
                   "        <applied_to_body>SET_BODY_ON_PLATE_{0}</applied_to_body>\n"
                   "        <force_expressed_in_body>ground</force_expressed_in_body>\n"
                   "        <point_expressed_in_body>ground</point_expressed_in_body>\n"
                   "        <force_identifier>ground_force_{0}_v</force_identifier>\n"
                   "        <point_identifier>ground_force_{0}_p</point_identifier>\n"
                   "        <torque_identifier>ground_torque_{0}_</torque_identifier>\n"
                   "        <data_source_name>{1}</data_source_name>\n"
                   "      </ExternalForce>\n",
                   i, XmlText(datafile));
  }
  fmt::format_to(std::back_inserter(out), "    </objects>\n    <groups />\n    <datafile>{}</datafile>\n",
                 XmlText(datafile));
  out += "  </ExternalLoads>\n</OpenSimDocument>\n";
  return out;
}

std::string FormatEventsCsv(const C3dFile& file) {
  std::string out = "context,label,time_s,frame\n";
  for (const auto& e : file.events) {
    const std::string frame =
        file.point_rate_hz > 0 ? fmt::format("{}", std::llround(e.time_s * file.point_rate_hz) + 1) : std::string();
    fmt::format_to(std::back_inserter(out), "{},{},{:.9g},{}\n", CsvCell(e.context), CsvCell(e.label), e.time_s, frame);
  }
  return out;
}

}  // namespace kinefit::io
