#include "kinefit/io/force_plates.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/io/lines.h"
#include "kinefit/io/trc.h"

namespace kinefit::io {

namespace {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

const C3dParameter& Need(const C3dFile& file, std::string_view name, std::size_t values, int plate) {
  const C3dParameter* p = file.Find("FORCE_PLATFORM", name);
  if (p == nullptr) {
    throw InputError(fmt::format("FORCE_PLATFORM:{} is missing; expected it for plate {} of FORCE_PLATFORM:USED",
                                 name, plate + 1));
  }
  if (p->numbers.size() < values) {
    throw InputError(fmt::format("FORCE_PLATFORM:{} holds {} values; expected at least {} for plate {}", name,
                                 p->numbers.size(), values, plate + 1));
  }
  return *p;
}

// Metres per position unit (POINT:UNITS; mm when unknown, as the C3D reader assumes).
double PositionUnit(const C3dFile& file) {
  const double m = MetresPerUnit(file.point_units);
  return m > 0 ? m : 1e-3;
}

// Newton-metres per unit of a moment channel: "Nmm", "N.mm", "N*mm", "Nm", "N.m".
double MomentUnit(const std::string& units, double position_unit) {
  std::string u;
  for (char c : units) {
    if (c != '.' && c != '*' && c != ' ' && c != '-') u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (u == "nmm") return 1e-3;
  if (u == "nm") return 1.0;
  if (u == "ncm") return 1e-2;
  return position_unit;  // N × POINT:UNITS, as ezc3d assumes
}

double ForceUnit(const std::string& units) {
  std::string u;
  for (char c : units) u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return u == "kn" ? 1e3 : 1.0;
}

Eigen::Matrix3d PlateAxes(const std::array<Vec3, 4>& c, int plate) {
  Vec3 x = c[0] - c[1];
  Vec3 y = c[0] - c[3];
  Vec3 z = x.cross(y);
  if (x.norm() == 0 || z.norm() <= 1e-12 * x.norm() * y.norm()) {
    throw InputError(fmt::format("FORCE_PLATFORM:CORNERS of plate {} are degenerate (corner 1 - 2 and 1 - 4 are "
                                 "parallel or zero); expected the 4 corners of a rectangle",
                                 plate + 1));
  }
  y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x.normalized();
  R.col(1) = y.normalized();
  R.col(2) = z.normalized();
  return R;
}

// The plate-frame force and its moment about the surface centre of one sample (types 2-4).
void PlateFrameWrench(const ForcePlate& p, const Eigen::MatrixXd& analog, Eigen::Index s, Vec3& f, Vec3& m_centre) {
  auto ch = [&](std::size_t k) { return analog(s, p.channels[k]); };
  switch (p.type) {
    case 3: {
      const double fx12 = ch(0), fx34 = ch(1), fy14 = ch(2), fy23 = ch(3);
      const double fz1 = ch(4), fz2 = ch(5), fz3 = ch(6), fz4 = ch(7);
      const double a = p.origin_m.x(), b = p.origin_m.y();
      f = Vec3(fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4) * p.force_to_N;
      // Kistler's sensor-plane moments (a, b: sensor offsets from the centre).
      const Vec3 m_sensor(b * (fz1 + fz2 - fz3 - fz4), a * (fz2 + fz3 - fz1 - fz4),
                          b * (fx34 - fx12) + a * (fy14 - fy23));
      m_centre = m_sensor * p.force_to_N + f.cross(Vec3(0, 0, p.origin_m.z()));
      return;
    }
    default: {
      Vec6 raw;
      for (int k = 0; k < 6; ++k) raw(k) = ch(static_cast<std::size_t>(k));
      if (p.type == 4) raw = p.cal * raw;
      f = raw.head<3>() * p.force_to_N;
      m_centre = raw.tail<3>() * p.moment_to_Nm + f.cross(p.origin_m);
    }
  }
}

}  // namespace

std::vector<ForcePlate> ReadForcePlates(const C3dFile& file) {
  const C3dParameter* used = file.Find("FORCE_PLATFORM", "USED");
  if (used == nullptr || used->numbers.empty() || !(used->numbers[0] > 0)) return {};
  const int n = static_cast<int>(std::min(used->numbers[0], 255.0));
  const double pos_unit = PositionUnit(file);
  std::string force_units;
  if (const C3dParameter* u = file.Find("FORCE_PLATFORM", "UNITS"); u && !u->strings.empty()) force_units = u->strings[0];
  std::vector<ForcePlate> plates;
  for (int i = 0; i < n; ++i) {
    ForcePlate p;
    const C3dParameter& type = Need(file, "TYPE", static_cast<std::size_t>(i) + 1, i);
    p.type = static_cast<int>(type.numbers[static_cast<std::size_t>(i)]);
    if (p.type < 1 || p.type > 4) {
      throw InputError(fmt::format("FORCE_PLATFORM:TYPE of plate {} is {}; kinefit reads types 1, 2, 3 and 4", i + 1,
                                   p.type));
    }
    const C3dParameter& corners = Need(file, "CORNERS", 12 * (static_cast<std::size_t>(i) + 1), i);
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 3; ++k) p.corners_m[c](k) = corners.numbers[12 * i + 3 * c + k] * pos_unit;
      p.centre_m += p.corners_m[c] / 4.0;
    }
    if (!p.centre_m.allFinite()) {
      throw InputError(fmt::format("FORCE_PLATFORM:CORNERS of plate {} are not all finite numbers", i + 1));
    }
    p.R_lab_plate = PlateAxes(p.corners_m, i);
    const C3dParameter& origin = Need(file, "ORIGIN", 3 * (static_cast<std::size_t>(i) + 1), i);
    for (int k = 0; k < 3; ++k) p.origin_m(k) = origin.numbers[3 * i + k] * pos_unit;
    if (!p.origin_m.allFinite()) {
      throw InputError(fmt::format("FORCE_PLATFORM:ORIGIN of plate {} is not all finite numbers", i + 1));
    }
    if (p.type == 1) p.origin_m.head<2>().setZero();
    if (p.origin_m.z() > 0) p.origin_m = -p.origin_m;

    const C3dParameter* channel = file.Find("FORCE_PLATFORM", "CHANNEL");
    const std::size_t n_channels = p.type == 3 ? 8 : 6;
    const std::size_t rows = channel && !channel->dims.empty() ? static_cast<std::size_t>(channel->dims[0]) : 0;
    if (channel == nullptr || rows < n_channels || channel->numbers.size() < rows * (i + 1)) {
      throw InputError(fmt::format("FORCE_PLATFORM:CHANNEL does not hold {} channels for plate {} (type {})",
                                   n_channels, i + 1, p.type));
    }
    for (std::size_t k = 0; k < n_channels; ++k) {
      const double c = channel->numbers[rows * static_cast<std::size_t>(i) + k];
      if (!(c >= 1 && c <= static_cast<double>(file.analog.cols()))) {
        throw InputError(fmt::format("FORCE_PLATFORM:CHANNEL: plate {} channel {} is analog channel {}; expected 1 to {}",
                                     i + 1, k + 1, c, file.analog.cols()));
      }
      p.channels.push_back(static_cast<int>(c) - 1);
    }
    if (p.type == 4) {
      const C3dParameter& cal = Need(file, "CAL_MATRIX", 36 * (static_cast<std::size_t>(i) + 1), i);
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 6; ++c) p.cal(r, c) = cal.numbers[36 * i + r + 6 * c];
      }
      if (!p.cal.allFinite()) {
        throw InputError(fmt::format("FORCE_PLATFORM:CAL_MATRIX of plate {} is not all finite numbers", i + 1));
      }
    }
    const std::string& f_units = force_units.empty() ? file.analog_units[p.channels[0]] : force_units;
    p.force_to_N = ForceUnit(f_units);
    const std::size_t moment_channel = p.type == 1 ? 5 : 3;
    p.moment_to_Nm = p.type == 3 ? pos_unit : MomentUnit(file.analog_units[p.channels[moment_channel]], pos_unit);
    plates.push_back(std::move(p));
  }
  return plates;
}

PlateWrenches ComputeWrenches(const C3dFile& file, const ForcePlate& p, double cop_min_force_N) {
  const Eigen::Index n = file.analog.rows();
  PlateWrenches w;
  w.force_N.resize(n, 3);
  w.moment_centre_Nm.resize(n, 3);
  w.cop_m.resize(n, 3);
  w.free_moment_Nm.resize(n, 3);
  const double pos_unit = PositionUnit(file);
  for (Eigen::Index s = 0; s < n; ++s) {
    Vec3 f, m;
    Vec3 cop = Vec3::Zero();  // plate frame, from the centre
    if (p.type == 1) {
      f = Vec3(file.analog(s, p.channels[0]), file.analog(s, p.channels[1]), file.analog(s, p.channels[2])) *
          p.force_to_N;
      cop = Vec3(file.analog(s, p.channels[3]), file.analog(s, p.channels[4]), 0) * pos_unit;
      const Vec3 tz(0, 0, file.analog(s, p.channels[5]) * p.moment_to_Nm);
      m = cop.cross(f) + tz;
    } else {
      PlateFrameWrench(p, file.analog, s, f, m);
      if (std::abs(f.z()) > cop_min_force_N && f.z() != 0) {
        cop = Vec3(-m.y() / f.z(), m.x() / f.z(), 0);
      } else {
        ++w.cop_at_centre;
      }
    }
    // The moment about the COP: only its normal component is left (the free moment).
    Vec3 free = m + f.cross(cop);
    free.head<2>().setZero();
    w.force_N.row(s) = (p.R_lab_plate * f).transpose();
    w.moment_centre_Nm.row(s) = (p.R_lab_plate * m).transpose();
    w.cop_m.row(s) = (p.R_lab_plate * cop + p.centre_m).transpose();
    w.free_moment_Nm.row(s) = (p.R_lab_plate * free).transpose();
  }
  return w;
}

}  // namespace kinefit::io
