// Force platforms: hand-made plates of every type against wrenches known by
// construction, and walking2.c3d against OpenSim's own GRF tables.
#include "kinefit/io/force_plates.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "io/c3d_builder.h"
#include "io/io_test_util.h"
#include "kinefit/io/opensim_export.h"
#include "kinefit/io/sto.h"

namespace kinefit::io {
namespace {

using testing::C3dBuilder;
using testing::SharedData;
using testing::ThrowsInputError;
using Vec3 = Eigen::Vector3d;

// A plate whose axes are the lab's rotated by π about x (plate z down, as AMTI/Bertec
// mount them): corners 1..4 at (+x,+y), (-x,+y), (-x,-y), (+x,-y) in plate axes around a
// centre at (0.5, 0.3, 0) m. The lab coordinates of plate vector v are (vx, -vy, -vz).
constexpr double kHalfX_mm = 200, kHalfY_mm = 300;
const Vec3 kCentre_m(0.5, 0.3, 0.0);
Vec3 ToLab(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }

// `points`: per frame x y z residual of each label (default: one point "A" at the origin).
C3dBuilder PlateFile(int type, const std::vector<std::vector<double>>& samples, std::vector<double> origin_mm,
                     const std::vector<std::string>& labels = {"A"}, const std::vector<std::vector<double>>& points = {}) {
  C3dBuilder b;
  const int channels = static_cast<int>(samples.front().size());
  b.analog_channels = channels;
  b.samples_per_frame = 1;
  b.Standard(labels, static_cast<int>(samples.size()));
  b.Int(2, "USED", {static_cast<double>(channels)});
  std::vector<std::string> units(static_cast<std::size_t>(channels), "N");
  if (type != 3) units[3] = units[4] = units[5] = "Nmm";
  if (type == 1) units[3] = units[4] = "mm";
  b.Chars(2, "UNITS", units, 3);
  b.Group(3, "FORCE_PLATFORM");
  b.Int(3, "USED", {1});
  b.Int(3, "TYPE", {static_cast<double>(type)});
  std::vector<double> corners;
  const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
  for (int c = 0; c < 4; ++c) {
    const Vec3 lab = kCentre_m * 1000 + ToLab(Vec3(sx[c] * kHalfX_mm, sy[c] * kHalfY_mm, 0));
    corners.insert(corners.end(), {lab.x(), lab.y(), lab.z()});
  }
  b.Float(3, "CORNERS", corners, {3, 4, 1});
  b.Float(3, "ORIGIN", origin_mm, {3, 1});
  std::vector<double> ch;
  for (int c = 1; c <= channels; ++c) ch.push_back(c);
  b.Int(3, "CHANNEL", ch, {channels, 1});
  for (std::size_t f = 0; f < samples.size(); ++f) {
    if (points.empty()) b.data.insert(b.data.end(), {0, 0, 0, 0});
    else b.data.insert(b.data.end(), points[f].begin(), points[f].end());
    b.data.insert(b.data.end(), samples[f].begin(), samples[f].end());
  }
  return b;
}

// A foot pushing with force F (plate frame, N) at COP c (plate frame, m, on the surface)
// with free moment Tz (N·m): what every type must give back.
struct Truth {
  Vec3 force_N, cop_m;
  double tz_Nm;
  Vec3 MomentAboutCentre() const { return cop_m.cross(force_N) + Vec3(0, 0, tz_Nm); }
};
const Truth kTruth{Vec3(30, -45, 700), Vec3(0.05, -0.08, 0), 2.5};
// float storage of the channels: ~6e-8 relative, on values up to 1e3.
constexpr double kTol = 1e-4;

// `centre_tol`: corners stored as floats in metres are exact to ~1e-8 only.
void ExpectTruth(const C3dFile& f, int type, double centre_tol = 1e-9) {
  SCOPED_TRACE(::testing::Message() << "type " << type);
  const std::vector<ForcePlate> plates = ReadForcePlates(f);
  ASSERT_EQ(plates.size(), 1u);
  EXPECT_EQ(plates[0].type, type);
  EXPECT_TRUE(plates[0].centre_m.isApprox(kCentre_m, centre_tol)) << plates[0].centre_m.transpose();
  const PlateWrenches w = ComputeWrenches(f, plates[0]);
  ASSERT_EQ(w.force_N.rows(), 1);
  EXPECT_LT((w.force_N.row(0).transpose() - ToLab(kTruth.force_N)).norm(), kTol);
  EXPECT_LT((w.cop_m.row(0).transpose() - (kCentre_m + ToLab(kTruth.cop_m))).norm(), kTol * 1e-3);
  EXPECT_LT((w.moment_centre_Nm.row(0).transpose() - ToLab(kTruth.MomentAboutCentre())).norm(), kTol);
  EXPECT_LT((w.free_moment_Nm.row(0).transpose() - ToLab(Vec3(0, 0, kTruth.tz_Nm))).norm(), kTol);
}

TEST(ForcePlates, Type1ForcesAndCentreOfPressure) {
  const Truth& t = kTruth;
  const C3dFile f = ParseC3d(PlateFile(1, {{t.force_N.x(), t.force_N.y(), t.force_N.z(), t.cop_m.x() * 1e3,
                                            t.cop_m.y() * 1e3, t.tz_Nm * 1e3}},
                                       {0, 0, -40}).Build(),
                             "type1.c3d");
  ExpectTruth(f, 1);
}

TEST(ForcePlates, Type2WithOriginBelowTheSurfaceEitherSign) {
  // Transducer 40 mm below the surface centre, offset 3 and -2 mm: the sensor measures the
  // moment about itself, M_sensor = M_centre + (centre - sensor) × F... with the vector
  // from the sensor to the centre r, M_centre = M_sensor + F × r.
  const Vec3 r_m(0.003, -0.002, -0.040);
  const Vec3 m_sensor = kTruth.MomentAboutCentre() - kTruth.force_N.cross(r_m);
  for (double sign : {1.0, -1.0}) {
    const C3dFile f = ParseC3d(PlateFile(2, {{kTruth.force_N.x(), kTruth.force_N.y(), kTruth.force_N.z(),
                                              m_sensor.x() * 1e3, m_sensor.y() * 1e3, m_sensor.z() * 1e3}},
                                         {sign * 3, sign * -2, sign * -40}).Build(),
                               "type2.c3d");
    ExpectTruth(f, 2);
  }
}

// The same push stored in other units (ezc3d's and BTK's reading: positions in
// POINT:UNITS, forces in the force channel's ANALOG:UNITS or FORCE_PLATFORM:UNITS, moments
// in the moment channel's ANALOG:UNITS, else N × POINT:UNITS): every variant gives the
// wrench of kTruth in SI.
TEST(ForcePlates, UnitsOfPositionsForcesAndMoments) {
  const Vec3 r_m(0, 0, -0.040);
  const Vec3 m_sensor = kTruth.MomentAboutCentre() - kTruth.force_N.cross(r_m);
  auto param = [](C3dBuilder& b, const std::string& name) -> C3dBuilder::Param& {
    for (auto& p : b.params) {
      if (p.name == name && (name != "UNITS" || p.group_id == 2)) return p;
    }
    throw std::runtime_error("no parameter " + name);
  };
  struct Variant {
    const char* what;
    double position_unit_m, force_unit_N, moment_unit_Nm;
    const char* point_units;
    std::vector<std::string> analog_units;
    const char* plate_units = nullptr;  // FORCE_PLATFORM:UNITS
  };
  const std::vector<Variant> variants{
      {"mm, N, Nmm", 1e-3, 1, 1e-3, "mm", {"N", "N", "N", "Nmm", "Nmm", "Nmm"}},
      {"m, N, N.m", 1, 1, 1, "m", {"N", "N", "N", "N.m", "N.m", "N.m"}},
      {"m, N, moment unit unknown: N x m", 1, 1, 1, "m", {"N", "N", "N", "", "", ""}},
      {"mm, N, moment unit unknown: N x mm", 1e-3, 1, 1e-3, "mm", {"N", "N", "N", "V", "V", "V"}},
      {"mm, kN, N.mm", 1e-3, 1e3, 1e-3, "mm", {"kN", "kN", "kN", "N.mm", "N.mm", "N.mm"}},
      {"cm, FORCE_PLATFORM:UNITS kN over the channels' N, Ncm", 1e-2, 1e3, 1e-2, "cm", {"N", "N", "N", "Ncm", "Ncm", "Ncm"}, "kN"},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.what);
    const Vec3 f = kTruth.force_N / v.force_unit_N, m = m_sensor / v.moment_unit_Nm;
    C3dBuilder b = PlateFile(2, {{f.x(), f.y(), f.z(), m.x(), m.y(), m.z()}}, {0, 0, -40});
    for (double& x : param(b, "CORNERS").numbers) x *= 1e-3 / v.position_unit_m;
    for (double& x : param(b, "ORIGIN").numbers) x *= 1e-3 / v.position_unit_m;
    for (auto& p : b.params) {
      if (p.group_id == 1 && p.name == "UNITS") {
        p.chars = v.point_units;
        p.dims = {static_cast<int>(p.chars.size())};
      }
    }
    C3dBuilder::Param& units = param(b, "UNITS");
    units.chars.clear();
    for (const auto& u : v.analog_units) units.chars += (u + "    ").substr(0, 4);
    units.dims = {4, 6};
    if (v.plate_units) b.Chars(3, "UNITS", {v.plate_units}, 2);
    ExpectTruth(ParseC3d(b.Build(), "units.c3d"), 2, 1e-7);
  }
}

TEST(ForcePlates, Type4AppliesTheCalibrationMatrix) {
  // Channels in volts; CAL_MATRIX (6x6, first index the row) maps them to N and N·mm.
  const Vec3 r_m(0, 0, -0.040);
  const Vec3 m_sensor = kTruth.MomentAboutCentre() - kTruth.force_N.cross(r_m);
  Eigen::Matrix<double, 6, 1> loads;
  loads << kTruth.force_N, m_sensor * 1e3;
  Eigen::Matrix<double, 6, 6> cal;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) cal(r, c) = (r == c ? 500.0 : 0.0) + 3.0 * (r + 1) - 2.0 * c;
  }
  const Eigen::Matrix<double, 6, 1> volts = cal.lu().solve(loads);
  C3dBuilder b = PlateFile(4, {{volts(0), volts(1), volts(2), volts(3), volts(4), volts(5)}}, {0, 0, -40});
  std::vector<double> cal_values;
  for (int c = 0; c < 6; ++c) {
    for (int r = 0; r < 6; ++r) cal_values.push_back(cal(r, c));
  }
  b.Float(3, "CAL_MATRIX", cal_values, {6, 6, 1});
  ExpectTruth(ParseC3d(b.Build(), "type4.c3d"), 4);
}

TEST(ForcePlates, Type3KistlerEightChannels) {
  // Sensors at (±a, ±b) 40 mm below the surface: pick the 8 channel forces that produce
  // the truth's force and moment about the centre.
  const double a = 0.12, b = 0.2, az0 = -0.040;
  const Vec3 F = kTruth.force_N;
  const Vec3 m_sensor = kTruth.MomentAboutCentre() - F.cross(Vec3(0, 0, az0));
  // Mx = b (fz1 + fz2 - fz3 - fz4), My = a (fz2 + fz3 - fz1 - fz4), Fz = Σ fz.
  const double p = m_sensor.x() / b, q = m_sensor.y() / a;
  const double fz1 = (F.z() + p - q) / 4, fz2 = (F.z() + p + q) / 4, fz3 = (F.z() - p + q) / 4,
               fz4 = (F.z() - p - q) / 4;
  // Mz = b (fx34 - fx12) + a (fy14 - fy23): split it all onto the x pair.
  const double d = m_sensor.z() / b;
  const double fx12 = (F.x() - d) / 2, fx34 = (F.x() + d) / 2, fy14 = F.y() / 2, fy23 = F.y() / 2;
  const C3dFile f = ParseC3d(
      PlateFile(3, {{fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4}}, {a * 1e3, b * 1e3, az0 * 1e3}).Build(),
      "type3.c3d");
  ExpectTruth(f, 3);
}

TEST(ForcePlates, ZeroVerticalForceKeepsTheCopAtTheCentre) {
  const C3dFile f = ParseC3d(PlateFile(2, {{1, 2, 0, 300, -200, 50}}, {0, 0, -40}).Build(), "unloaded.c3d");
  const PlateWrenches w = ComputeWrenches(f, ReadForcePlates(f)[0]);
  EXPECT_EQ(w.cop_at_centre, 1u);
  EXPECT_TRUE(w.cop_m.row(0).transpose().isApprox(kCentre_m, 1e-12));
  EXPECT_TRUE(w.cop_m.allFinite() && w.free_moment_Nm.allFinite());
}

// Which foot is on the plate (io::FeetOnPlates): a type-1 plate loaded with 700 N at
// the COP of kTruth, i.e. lab (0.55, 0.38, 0) m, and heel and toe markers of both feet.
struct FeetCase {
  std::vector<std::string> labels{"LHEE", "LTOE", "RHEE", "RTOE"};
  Vec3 left_mm{530, 300, 60}, right_mm{850, 250, 60};  // heels; toes 200 mm further along y
  double fz_N = 700;
};
C3dFile FeetFile(const FeetCase& c, int frames = 10, bool alternate = false) {
  std::vector<std::vector<double>> samples, points;
  for (int f = 0; f < frames; ++f) {
    const bool swap = alternate && f % 2 == 1;
    const Vec3 l = swap ? c.right_mm : c.left_mm, r = swap ? c.left_mm : c.right_mm;
    const Vec3 toe(0, 200, -30);
    std::vector<double> row;
    for (const Vec3& p : {l, Vec3(l + toe), r, Vec3(r + toe)}) row.insert(row.end(), {p.x(), p.y(), p.z(), 0});
    points.push_back(row);
    // Type 1 in plate axes: the lab's turned by π about x, so a push down on the plate is +z.
    samples.push_back({0, 0, c.fz_N, kTruth.cop_m.x() * 1e3, kTruth.cop_m.y() * 1e3, 0});
  }
  return ParseC3d(PlateFile(1, samples, {0, 0, -40}, c.labels, points).Build(), "feet.c3d");
}

TEST(ForcePlates, TheFootOnThePlateIsTheOneAtItsCentreOfPressure) {
  FeetCase left;
  C3dFile f = FeetFile(left);
  PlateFeet feet = FeetOnPlates(f, ReadForcePlates(f));
  ASSERT_EQ(feet.body.size(), 1u);
  EXPECT_EQ(feet.body[0], "calcn_l") << feet.notes[0];
  EXPECT_NE(feet.notes[0].find("left foot"), std::string::npos) << feet.notes[0];
  EXPECT_NE(feet.notes[0].find("100 % of 10 contact frames"), std::string::npos) << feet.notes[0];

  FeetCase right = left;
  std::swap(right.left_mm, right.right_mm);
  right.labels = {"L.Heel", "L.Toe.Tip", "R.Heel", "R.Toe.Tip"};  // OpenSim's gait2354 spelling
  f = FeetFile(right);
  EXPECT_EQ(FeetOnPlates(f, ReadForcePlates(f), "foot_l", "foot_r").body[0], "foot_r");
}

TEST(ForcePlates, NoFootIsNamedWhenTheMarkersCannotTell) {
  FeetCase unloaded;
  unloaded.fz_N = 5;  // below the 20 N of a contact
  C3dFile f = FeetFile(unloaded);
  PlateFeet feet = FeetOnPlates(f, ReadForcePlates(f));
  EXPECT_EQ(feet.body[0], "");
  EXPECT_NE(feet.notes[0].find("no frame"), std::string::npos) << feet.notes[0];

  f = FeetFile(FeetCase(), 10, true);  // the feet take turns: a single-belt treadmill
  feet = FeetOnPlates(f, ReadForcePlates(f));
  EXPECT_EQ(feet.body[0], "");
  EXPECT_NE(feet.notes[0].find("both feet"), std::string::npos) << feet.notes[0];

  FeetCase far;
  far.left_mm = {1530, 300, 60};
  far.right_mm = {-900, 300, 60};
  f = FeetFile(far);
  feet = FeetOnPlates(f, ReadForcePlates(f));
  EXPECT_EQ(feet.body[0], "");
  EXPECT_NE(feet.notes[0].find("no foot marker near"), std::string::npos) << feet.notes[0];

  FeetCase unnamed;
  unnamed.labels = {"A", "B", "C", "D"};
  f = FeetFile(unnamed);
  feet = FeetOnPlates(f, ReadForcePlates(f));
  EXPECT_EQ(feet.body[0], "");
  EXPECT_NE(feet.notes[0].find("no foot markers"), std::string::npos) << feet.notes[0];
}

TEST(ForcePlates, BadParametersAreNamed) {
  C3dBuilder b = PlateFile(2, {{1, 2, 3, 4, 5, 6}}, {0, 0, -40});
  b.params[b.params.size() - 1].numbers = {1, 2, 3, 4, 5, 9};  // CHANNEL: channel 9 of 6
  const C3dFile f = ParseC3d(b.Build(), "channel.c3d");
  EXPECT_TRUE(ThrowsInputError([&] { ReadForcePlates(f); }, {"FORCE_PLATFORM:CHANNEL", "plate 1", "channel 9"}));
  C3dBuilder c = PlateFile(2, {{1, 2, 3, 4, 5, 6}}, {0, 0, -40});
  c.params[9].numbers = {7};  // TYPE
  const C3dFile g = ParseC3d(c.Build(), "type.c3d");
  EXPECT_TRUE(ThrowsInputError([&] { ReadForcePlates(g); }, {"FORCE_PLATFORM:TYPE", "is 7"}));
}

// --- The writer keeps plates, analogs and events ------------------------------------

void ExpectSameWrenches(const C3dFile& a, const C3dFile& b) {
  const std::vector<ForcePlate> pa = ReadForcePlates(a), pb = ReadForcePlates(b);
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].type, pb[i].type);
    EXPECT_EQ(pa[i].channels, pb[i].channels);
    const PlateWrenches wa = ComputeWrenches(a, pa[i]), wb = ComputeWrenches(b, pb[i]);
    // float storage of corners, origin and samples: ~1e-7 relative.
    EXPECT_TRUE(wa.force_N.isApprox(wb.force_N, 1e-6)) << i;
    EXPECT_TRUE(wa.moment_centre_Nm.isApprox(wb.moment_centre_Nm, 1e-6)) << i;
    EXPECT_TRUE(wa.cop_m.isApprox(wb.cop_m, 1e-6)) << i;
  }
}

TEST(ForcePlates, WriterKeepsPlatesInMillimetresWhateverThePointUnits) {
  // The same plate described in metres: corners and origin must come back in mm.
  C3dBuilder b = PlateFile(2, {{30, -45, 700, 4000, -2500, 600}, {1, 2, 300, 50, 60, 7}}, {0, 0, -40});
  b.params[4].chars = "m ";  // POINT:UNITS
  for (auto& p : b.params) {
    if (p.name == "CORNERS" || p.name == "ORIGIN") {
      for (double& v : p.numbers) v *= 1e-3;
    }
  }
  b.header_events = {{0.01, "RHS"}};
  const C3dFile in = ParseC3d(b.Build(), "metres.c3d");
  ASSERT_EQ(in.point_units, "m");
  const C3dFile out = ParseC3d(FormatC3d(in), "again.c3d");
  EXPECT_EQ(out.point_units, "mm");
  EXPECT_NEAR(out.Find("FORCE_PLATFORM", "ORIGIN")->numbers[2], -40.0, 1e-4);
  ExpectSameWrenches(in, out);
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].label, "RHS");
  EXPECT_TRUE(out.analog.isApprox(in.analog, 1e-7));
}

TEST(ForcePlatesSharedData, Walking2SurvivesAC3dRoundTrip) {
  const auto path = SharedData("c3d/opensim/walking2.c3d");
  KINEFIT_REQUIRE_SHARED(path);
  const C3dFile in = ReadC3d(path);
  const C3dFile out = ParseC3d(FormatC3d(in), "walking2_again.c3d");
  EXPECT_EQ(out.analog_labels, in.analog_labels);
  EXPECT_EQ(out.analog_units, in.analog_units);
  EXPECT_TRUE(out.analog == in.analog);  // floats written as floats
  ExpectSameWrenches(in, out);
  ASSERT_NE(out.Find("SUBJECTS", "NAMES"), nullptr);
  EXPECT_EQ(out.Find("SUBJECTS", "NAMES")->strings, in.Find("SUBJECTS", "NAMES")->strings);
}

// --- walking2.c3d against OpenSim's tables ------------------------------------------

// OpenSim's tables print 8 decimals: half of the last digit on top of 1e-6 relative.
bool Matches(double ours, double theirs) { return std::abs(ours - theirs) <= 1e-6 * std::abs(theirs) + 5e-9; }

void CompareGrf(const char* table_file, bool at_cop) {
  const auto c3d_path = SharedData("c3d/opensim/walking2.c3d");
  const auto table_path = SharedData(std::string("c3d/opensim/") + table_file);
  KINEFIT_REQUIRE_SHARED(c3d_path);
  const C3dFile f = ReadC3d(c3d_path);
  const NumericTable table = ReadSto(table_path);
  const std::vector<ForcePlate> plates = ReadForcePlates(f);
  ASSERT_EQ(plates.size(), 2u);
  ASSERT_EQ(f.analog.rows(), 9992);
  ASSERT_EQ(table.time_s.size(), 101u);
  double worst = 0;
  for (std::size_t k = 0; k < plates.size(); ++k) {
    const PlateWrenches w = ComputeWrenches(f, plates[k]);
    const std::string n = std::to_string(k + 1);
    for (std::size_t r = 0; r < table.time_s.size(); ++r) {
      const auto s = static_cast<Eigen::Index>(r + 1 == table.time_s.size() ? 9991 : 100 * r);
      ASSERT_NEAR(table.time_s[r], static_cast<double>(s) / 2000.0, 1e-8);
      for (int c = 0; c < 3; ++c) {
        const std::string axis = std::to_string(c + 1);
        const double f_N = w.force_N(s, c);
        const double p_mm = 1e3 * (at_cop ? w.cop_m(s, c) : plates[k].centre_m(c));
        const double m_Nmm = 1e3 * (at_cop ? w.free_moment_Nm(s, c) : w.moment_centre_Nm(s, c));
        const double ref[3] = {table.values(r, table.Column("f" + n + "_" + axis)),
                               table.values(r, table.Column("p" + n + "_" + axis)),
                               table.values(r, table.Column("m" + n + "_" + axis))};
        const double ours[3] = {f_N, p_mm, m_Nmm};
        for (int q = 0; q < 3; ++q) {
          EXPECT_TRUE(Matches(ours[q], ref[q])) << "fpm"[q] << n << "_" << axis << " row " << r << ": " << ours[q]
                                                << " vs OpenSim " << ref[q];
          if (ref[q] != 0) worst = std::max(worst, std::abs(ours[q] - ref[q]) / std::abs(ref[q]));
        }
      }
    }
  }
  std::printf("%s: max relative deviation from OpenSim %.3g\n", table_file, worst);
}

TEST(ForcePlatesSharedData, Walking2MatchesOpenSimAtThePlateOrigin) { CompareGrf("std_walking2_grfs.sto", false); }
TEST(ForcePlatesSharedData, Walking2MatchesOpenSimAtTheCentreOfPressure) {
  CompareGrf("std_cop_walking2_grfs.sto", true);
}

}  // namespace
}  // namespace kinefit::io
