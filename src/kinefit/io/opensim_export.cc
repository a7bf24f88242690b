#include "kinefit/io/opensim_export.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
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

namespace {

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// 0 left, 1 right, -1 not a foot marker (see FeetOnPlates).
int FootMarkerSide(const std::string& label) {
  std::string u = Upper(label);
  const auto colon = u.rfind(':');  // "Subject:LHEE"
  if (colon != std::string::npos) u = u.substr(colon + 1);
  int side = -1;
  std::string rest;
  for (const auto& [prefix, s] : {std::pair{"LEFT", 0}, std::pair{"RIGHT", 1}, std::pair{"L", 0}, std::pair{"R", 1}}) {
    if (u.rfind(prefix, 0) == 0) {
      side = s;
      rest = u.substr(std::string_view(prefix).size());
      break;
    }
  }
  if (side < 0) return -1;
  if (!rest.empty() && (rest[0] == '.' || rest[0] == '_' || rest[0] == ' ')) rest.erase(0, 1);
  for (const char* key : {"HEE", "TOE", "MT", "FOOT", "CAL"}) {
    if (rest.rfind(key, 0) == 0) return side;
  }
  return -1;
}

}  // namespace

PlateFeet FeetOnPlates(const C3dFile& file, const std::vector<ForcePlate>& plates, const std::string& left_body,
                       const std::string& right_body, double min_force_N) {
  PlateFeet out;
  out.body.assign(plates.size(), "");
  std::vector<int> markers[2];
  for (int k = 0; k < file.num_points(); ++k) {
    const int side = FootMarkerSide(file.point_labels[static_cast<std::size_t>(k)]);
    if (side >= 0) markers[side].push_back(k);
  }
  const int spf = std::max(1, file.analog_samples_per_frame);
  for (std::size_t i = 0; i < plates.size(); ++i) {
    const std::string which = fmt::format("plate {}", i + 1);
    if (markers[0].empty() || markers[1].empty()) {
      out.notes.push_back(which + ": the file has no foot markers of both sides (HEE, TOE, MT, ... with L/R)");
      continue;
    }
    PlateWrenches w;
    try {
      w = ComputeWrenches(file, plates[i], min_force_N);
    } catch (const InputError& e) {
      out.notes.push_back(which + ": " + e.what());
      continue;
    }
    const Eigen::Vector3d normal = plates[i].R_lab_plate.col(2);
    // Contact: above min_force_N and 10 % of the plate's peak (unloaded plates drift by tens of N).
    double threshold = min_force_N;
    for (Eigen::Index a = 0; a < w.force_N.rows(); ++a) threshold = std::max(threshold, 0.1 * std::abs(w.force_N.row(a).dot(normal)));
    int contact = 0, nearer[2] = {0, 0};
    double distance_sum[2] = {0.0, 0.0};
    for (int f = 0; f < file.num_frames(); ++f) {
      const Eigen::Index a = static_cast<Eigen::Index>(f) * spf;
      if (a >= w.force_N.rows() || std::abs(w.force_N.row(a).dot(normal)) <= threshold) continue;
      const Eigen::Vector3d cop = w.cop_m.row(a).transpose();
      double d[2];
      for (int side = 0; side < 2; ++side) {
        d[side] = INFINITY;
        for (int k : markers[side]) {
          const Eigen::Vector3d p = file.points_m.block<1, 3>(f, 3 * k).transpose();
          if (!p.allFinite()) continue;
          const Eigen::Vector3d across = (p - cop) - (p - cop).dot(normal) * normal;
          d[side] = std::min(d[side], across.norm());
        }
      }
      if (!std::isfinite(d[0]) && !std::isfinite(d[1])) continue;
      ++contact;
      const int near = d[0] <= d[1] ? 0 : 1;
      ++nearer[near];
      distance_sum[near] += d[near];
    }
    if (contact == 0) {
      out.notes.push_back(which + ": no frame with foot markers where the plate carries more than " + fmt::format("{:g} N", threshold));
      continue;
    }
    const int side = nearer[0] >= nearer[1] ? 0 : 1;
    const double share = static_cast<double>(nearer[side]) / contact, mean_m = distance_sum[side] / nearer[side];
    const std::string foot = side == 0 ? "left" : "right";
    if (share < 0.8) {
      out.notes.push_back(fmt::format("{}: both feet on it (the {} foot nearer the COP in only {:.0f} % of {} contact frames)",
                                      which, foot, 100.0 * share, contact));
    } else if (mean_m > 0.3) {
      out.notes.push_back(fmt::format("{}: no foot marker near its COP (the {} foot's nearest is {:.0f} mm away on average)",
                                      which, foot, 1e3 * mean_m));
    } else {
      out.body[i] = side == 0 ? left_body : right_body;
      out.notes.push_back(fmt::format("{}: {} foot ({}) in {:.0f} % of {} contact frames, its markers {:.0f} mm from the COP on average",
                                      which, foot, out.body[i], 100.0 * share, contact, 1e3 * mean_m));
    }
  }
  return out;
}

std::string FormatExternalLoads(const std::string& name, const std::vector<std::string>& bodies, const std::string& datafile) {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n";
  fmt::format_to(std::back_inserter(out), "  <ExternalLoads name=\"{}\">\n    <objects>\n", XmlText(name));
  for (std::size_t i = 1; i <= bodies.size(); ++i) {
    const std::string& body = bodies[i - 1];
    if (body.empty()) {
      fmt::format_to(std::back_inserter(out),
                     "      <!-- Set applied_to_body to the body that stands on plate {0} (e.g. calcn_r): "
                     "kinefit could not tell from the markers. -->\n", i);
    }
    fmt::format_to(std::back_inserter(out),
                   "      <ExternalForce name=\"plate{0}\">\n"
                   "        <applied_to_body>{2}</applied_to_body>\n"
                   "        <force_expressed_in_body>ground</force_expressed_in_body>\n"
                   "        <point_expressed_in_body>ground</point_expressed_in_body>\n"
                   "        <force_identifier>ground_force_{0}_v</force_identifier>\n"
                   "        <point_identifier>ground_force_{0}_p</point_identifier>\n"
                   "        <torque_identifier>ground_torque_{0}_</torque_identifier>\n"
                   "        <data_source_name>{1}</data_source_name>\n"
                   "      </ExternalForce>\n",
                   i, XmlText(datafile), body.empty() ? fmt::format("SET_BODY_ON_PLATE_{}", i) : XmlText(body));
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
