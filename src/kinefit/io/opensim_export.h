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

// OpenSim's ExternalLoads document for a GrfTable of `plates` plates read from
// `datafile` (a name relative to the XML). Each ExternalForce is applied to a placeholder
// body that the user sets (which foot stood on which plate is not in the C3D).
std::string FormatExternalLoads(const std::string& name, std::size_t plates, const std::string& datafile);

// context,label,time_s,frame per event (frame: the nearest point frame number), RFC 4180
// quoting.
std::string FormatEventsCsv(const C3dFile& file);

}  // namespace kinefit::io
