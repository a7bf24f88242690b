// Force platforms of a C3D file (FORCE_PLATFORM group, C3D user guide ch. "Force
// platforms"): the plates' geometry from its parameters and, per analog sample, the
// wrench each plate measures, in the lab frame and SI units, as ezc3d's ForcePlatforms
// module and OpenSim's C3DFileAdapter compute them (types 1-4).
//
// Conventions (those of the C3D guide, ezc3d and BTK):
//  - CORNERS: 4 corners per plate, lab frame, POINT:UNITS. The plate's axes: x along
//    corner1 - corner2, z = x × (corner1 - corner4), y = z × x. Its centre is the mean of
//    the corners (on the working surface).
//  - ORIGIN: plate frame, POINT:UNITS, from the transducer origin to the surface centre;
//    for types 1-4 its z is made <= 0 (writers disagree on the sign; the surface is above
//    the transducer along -z of plate axes that point down).
//  - CHANNEL: 1-based analog channels per plate: type 1 Fx Fy Fz COPx COPy Tz; types 2, 4
//    Fx Fy Fz Mx My Mz (type 4 multiplied by CAL_MATRIX, first index the row);
//    type 3 (Kistler) Fx12 Fx34 Fy14 Fy23 Fz1 Fz2 Fz3 Fz4 with ORIGIN = (a, b, az0).
//  - Units: forces N unless FORCE_PLATFORM:UNITS / the channel's ANALOG:UNITS say
//    otherwise; moments in the channel's ANALOG:UNITS (Nmm, N.mm, Nm), else N × POINT:UNITS.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "kinefit/io/c3d.h"

namespace kinefit::io {

struct ForcePlate {
  int type = 0;                                // 1-4
  std::array<Eigen::Vector3d, 4> corners_m;    // lab frame
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  // mean of the corners, lab frame
  Eigen::Matrix3d R_lab_plate = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // plate frame, sign-normalised (z <= 0)
  std::vector<int> channels;                   // 0-based analog columns (6, or 8 for type 3)
  Eigen::Matrix<double, 6, 6> cal = Eigen::Matrix<double, 6, 6>::Identity();  // type 4
  double force_to_N = 1.0, moment_to_Nm = 1e-3;  // per analog unit
};

// Per analog sample (rows), lab frame. The wrench at the plate centre (force, moment) and
// its equivalent at the centre of pressure (cop, free moment along the plate's normal).
// Where |Fz| (plate frame) is at most `cop_min_force_N`, the COP is the centre and the
// free moment the whole moment there (an equivalent wrench, never NaN).
struct PlateWrenches {
  Eigen::MatrixXd force_N, moment_centre_Nm, cop_m, free_moment_Nm;  // samples × 3
  std::size_t cop_at_centre = 0;  // samples whose COP fell back to the centre
};

// The plates of FORCE_PLATFORM:USED. Throws InputError naming the parameter when one is
// missing or too short, a channel is outside the analog channels, a type is not 1-4 or the
// corners are degenerate. No FORCE_PLATFORM group, or USED = 0: no plates.
std::vector<ForcePlate> ReadForcePlates(const C3dFile& file);
PlateWrenches ComputeWrenches(const C3dFile& file, const ForcePlate& plate, double cop_min_force_N = 0.0);

}  // namespace kinefit::io
