// What is done to measurements before tracking, on request: a time range, and marker
// filtering as gait labs do it before inverse kinematics: a zero-lag 4th-order
// Butterworth low-pass (a 2nd-order section run forwards and backwards, its cutoff
// corrected so that the pair has -3 dB at the requested frequency; Winter, Biomechanics
// and Motor Control of Human Movement, 4th ed., §3.4.4). Gaps are respected: each run of
// valid samples is filtered on its own, never across a missing sample.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "kinefit/motion/measurements.h"

namespace kinefit {

// The frames with T0 ≤ time ≤ T1 (events inside kept). Throws InputError, giving the
// trial's time span, when T0 > T1 or (unless `allow_empty`: a block of the trial) no
// frame lies in the range.
Measurements CropToTimeRange(const Measurements& m, double t0_s, double t1_s, bool allow_empty = false);

// The gain |H(f)| of the zero-lag filter (both passes) with cutoff `cutoff_hz` at
// sample rate `rate_hz`: 1/sqrt(2) at the cutoff; the analytic reference for tests.
double LowpassGain(double f_hz, double cutoff_hz, double rate_hz);

// Filters `x` (evenly sampled at `rate_hz`) in place, forwards then backwards, with the
// ends padded by reflection so that a segment starts and ends without a transient.
void LowpassInPlace(std::span<double> x, double cutoff_hz, double rate_hz);

// Filters the position of every position-measuring sensor, each run of valid samples on
// its own (runs shorter than 4 samples are kept as they are). Orientations are kept.
// Throws InputError unless the frames are evenly spaced and 0 < cutoff < rate / 2.
// Returns a note for the outputs ("low-pass 6 Hz ...").
std::string LowpassMarkers(Measurements& m, double cutoff_hz);

}  // namespace kinefit
