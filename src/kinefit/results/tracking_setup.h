// `kinefit ik`'s tracking settings as its command line names them (strings, degrees,
// locks as JOINT:AXES text), turned into TrackingOptions, and the step from a loaded
// model and raw lab measurements to what Track() takes (locks, sensor map). One
// implementation for the CLI and the Python module, so both give the same result and the
// same messages.
#pragma once

#include <string>
#include <vector>

#include "kinefit/ik/tracking.h"
#include "kinefit/model/model_spec.h"

namespace kinefit {

struct TrackingSettings {
  std::string solver = "lm";             // lm | penalty
  std::string weights;                   // YAML weights file (ik/weights_file.h); empty: none
  std::string robust;                    // huber | cauchy; empty: none
  std::string dropout_policy = "remove"; // remove | hold
  std::vector<std::string> locks;        // JOINT:AXES[:STIFFNESS|hard][@T0-T1]
  double rate_hz = 0.0;                  // > 0: resample to this rate
  double fill_gaps_s = 0.0;              // > 0: interpolate gaps up to this long
  double smooth_deg = 0.0;               // > 0: constant-velocity prior on every frame, σ in degrees per frame
  bool realtime = false, allow_underdetermined = false;
};

// JOINT:AXES[:STIFFNESS|hard][@T0-T1] → one lock per axis. Throws InputError quoting
// "--lock '<text>'" and the expected form.
std::vector<LockSpec> ParseLockArg(const std::string& text);
std::vector<LockSpec> ExpandLocks(const std::vector<std::string>& args);

// The options for `model` (the model with its locks; a weights file names its sensors).
// Throws InputError naming the option (--solver, --dropout-policy, --smooth, ...).
TrackingOptions MakeTrackingOptions(const TrackingSettings& settings, const Model& model);

struct TrackingInputs {
  Model model;                       // with the locks, and the map's sensors when it had none
  Measurements data;                 // through the map
  std::vector<std::string> notes;    // the map's notes for the user
  bool sensors_from_map = false;     // the model's sensors were placed from the map and data
  std::string map_source;            // "builtin:gait2354" or the map file
};
// `map`: a built-in sensor map or a file; empty: the data's labels are the model's
// sensors. Throws InputError when the model has no sensors and no map gives them.
TrackingInputs PrepareTrackingInputs(Model model, Measurements data, const std::string& map,
                                     const std::vector<std::string>& locks);

}  // namespace kinefit
