// A C3D's analog channels, force plates and events as OpenSim's files: the analog table
// (.sto), ground reaction forces in OpenSim's external-loads columns (.mot) with the
// ExternalLoads XML that applies them, and the events (.csv). Values stay in the lab's
// axes (OpenSim models are y up: rotate with a sensor map's data_frame or in OpenSim).
#pragma once

#include <string>
#include <vector>

#include "kinefit/io/c3d.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/io/sto.h"

namespace kinefit::io {

// Analog sample times on the recording's clock: (first_frame − 1)/rate + s/analog_rate
// (the points' and events' clock). Throws InputError without a valid analog rate.
std::vector<double> AnalogTimes(const C3dFile& file);

// Every analog channel, scaled, by its label (DataRate = the analog rate).
NumericTable AnalogTable(const C3dFile& file);

// Where the GRF's point of application is: the plate centre (the wrench's moment about
// it in ground_torque) or the centre of pressure (only the free moment is left).
enum class GrfPoint { kPlateCentre, kCentreOfPressure };

// Per plate i (1-based) the columns ground_force_<i>_vx vy vz (N), ground_force_<i>_px
// py pz (m) and ground_torque_<i>_x y z (N·m), lab frame, at the analog rate. Throws
// InputError when there are no force plates. `warnings` gets the COP fall-backs.
NumericTable GrfTable(const C3dFile& file, GrfPoint point, std::vector<std::string>* warnings = nullptr);

// Which foot stood on each plate, from the markers: over the point frames where the plate
// carries more than `min_force_N` and 10 % of its peak along its normal, the centre of pressure is compared
// with each side's foot markers (labels with a side, L/R or left/right, and HEE, HEEL,
// TOE, MT, MTP, FOOT, CAL or CALCN: LHEE, R.Toe.Tip, RMT5, ...; distance across the
// plate's normal to the side's nearest marker). A plate goes to a side when that foot is
// the nearer one in at least 80 % of its contact frames and within 0.3 m of the COP; its
// body is then `left_body` or `right_body`. Otherwise (no contact, no foot markers, both
// feet on one plate as on a single-belt treadmill) the entry is empty and `notes` says
// why. Never throws for the data (a plate whose wrenches cannot be computed is skipped).
struct PlateFeet {
  std::vector<std::string> body;   // per plate; empty: unknown
  std::vector<std::string> notes;  // per plate, how it was decided ("plate 1: left foot in 97 % of 312 contact frames")
};
PlateFeet FeetOnPlates(const C3dFile& file, const std::vector<ForcePlate>& plates, const std::string& left_body = "calcn_l",
                       const std::string& right_body = "calcn_r", double min_force_N = 20.0);

// OpenSim's ExternalLoads document for a GrfTable of bodies.size() plates read from
// `datafile` (a name relative to the XML). Plate i's ExternalForce is applied to
// bodies[i]; an empty name becomes the placeholder SET_BODY_ON_PLATE_<i> with a comment.
std::string FormatExternalLoads(const std::string& name, const std::vector<std::string>& bodies, const std::string& datafile);

// context,label,time_s,frame per event (frame: the nearest point frame number), RFC 4180
// quoting.
std::string FormatEventsCsv(const C3dFile& file);

}  // namespace kinefit::io
