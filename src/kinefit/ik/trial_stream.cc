#include "kinefit/ik/trial_stream.h"

#include <algorithm>

#include "kinefit/common/error.h"
#include "kinefit/ik/checks.h"
#include "kinefit/math/so3.h"

namespace kinefit {

Sample InterpolateSamples(const Sample& a, const Sample& b, double t) {
  Sample s;
  s.quality = std::min(a.quality, b.quality);
  s.p_world = (1.0 - t) * a.p_world + t * b.p_world;
  s.R_world = Slerp(a.R_world, b.R_world, t);
  return s;
}

// --- GapFiller ------------------------------------------------------------------------

namespace {
constexpr std::uint64_t kNone = ~std::uint64_t(0);
}  // namespace

void GapFiller::Reset(std::size_t num_sensors, double max_gap_s, double quality) {
  ns_ = num_sensors;
  max_gap_s_ = max_gap_s;
  quality_ = quality;
  closed_ = false;
  head_ = count_ = 0;
  first_ = 0;
  previous_.assign(ns_, Sample{});
  previous_t_.assign(ns_, 0.0);
  has_previous_.assign(ns_, 0);
  end_.assign(ns_, kNone);
  searched_to_.assign(ns_, 0);
}

const Sample& GapFiller::At(std::uint64_t frame, std::size_t s) const {
  const std::size_t slot = (head_ + static_cast<std::size_t>(frame - first_)) % capacity_;
  return ring_[slot * ns_ + s];
}

void GapFiller::Push(double time_s, std::span<const Sample> samples) {
  if (count_ == capacity_) {  // grows until it holds the look-ahead; then never again
    const std::size_t capacity = std::max<std::size_t>(16, 2 * capacity_);
    std::vector<double> time(capacity);
    std::vector<Sample> ring(capacity * ns_);
    for (std::size_t k = 0; k < count_; ++k) {
      const std::size_t slot = (head_ + k) % capacity_;
      time[k] = time_[slot];
      std::copy_n(ring_.begin() + static_cast<std::ptrdiff_t>(slot * ns_), ns_, ring.begin() + static_cast<std::ptrdiff_t>(k * ns_));
    }
    time_ = std::move(time);
    ring_ = std::move(ring);
    capacity_ = capacity;
    head_ = 0;
  }
  const std::size_t slot = (head_ + count_) % capacity_;
  time_[slot] = time_s;
  std::copy(samples.begin(), samples.end(), ring_.begin() + static_cast<std::ptrdiff_t>(slot * ns_));
  ++count_;
}

void GapFiller::Close() { closed_ = true; }

bool GapFiller::Pop(double& time_s, std::vector<Sample>& samples, bool& filled) {
  if (count_ == 0) return false;
  const double t = time_[head_];
  const double newest_t = time_[(head_ + count_ - 1) % capacity_];
  // A gap through this frame that can be filled ends within max_gap_s of it.
  if (max_gap_s_ > 0.0 && !closed_ && !(newest_t > t + max_gap_s_ + 1e-9)) return false;
  const std::uint64_t k = first_, last = first_ + count_ - 1;
  samples.resize(ns_);
  filled = false;
  for (std::size_t s = 0; s < ns_; ++s) {
    const Sample& x = At(k, s);
    samples[s] = x;
    if (x.valid()) {
      previous_[s] = x;
      previous_t_[s] = t;
      has_previous_[s] = 1;
      continue;
    }
    if (max_gap_s_ <= 0.0 || !has_previous_[s]) continue;
    if (end_[s] == kNone || end_[s] <= k) {
      std::uint64_t j = std::max(k + 1, searched_to_[s]);
      while (j <= last && !At(j, s).valid()) ++j;
      searched_to_[s] = j;
      end_[s] = j <= last ? j : kNone;
    }
    if (end_[s] == kNone) continue;
    const double t1 = time_[(head_ + static_cast<std::size_t>(end_[s] - first_)) % capacity_];
    const double t0 = previous_t_[s];
    if (t1 - t0 > max_gap_s_ + 1e-9) continue;
    samples[s] = InterpolateSamples(previous_[s], At(end_[s], s), (t - t0) / (t1 - t0));
    samples[s].quality = quality_;
    filled = true;
  }
  time_s = t;
  head_ = (head_ + 1) % capacity_;
  --count_;
  ++first_;
  return true;
}

// --- PreparedFrames -------------------------------------------------------------------

PreparedFrames::PreparedFrames(const Model& model, FrameBlocks& blocks, const TrackingOptions& options)
    : model_(model), blocks_(blocks) {
  blocks_.Rewind();
  mapped_ = MapToModel(model_, blocks_.sensors());
  filler_.Reset(mapped_.num_sensors(), options.max_gap_fill_s, options.gap_fill_quality);
  fill_ = options.max_gap_fill_s > 0.0;
}

bool PreparedFrames::Next(TrackerFrame& frame) {
  const std::size_t ns = mapped_.num_sensors();
  if (!fill_) {
    while (next_ == mapped_.num_frames()) {
      if (!blocks_.Next(raw_)) return false;
      mapped_ = MapToModel(model_, raw_);
      next_ = 0;
    }
    frame = {mapped_.time_s[next_], std::span<const Sample>(mapped_.samples.data() + next_ * ns, ns), false};
    ++next_;
    return true;
  }
  for (;;) {
    if (filler_.Pop(frame.time_s, out_, frame.gap_filled)) {
      frame.samples = out_;
      return true;
    }
    if (closed_) return false;
    if (next_ < mapped_.num_frames()) {
      filler_.Push(mapped_.time_s[next_], std::span<const Sample>(mapped_.samples.data() + next_ * ns, ns));
      ++next_;
    } else if (blocks_.Next(raw_)) {
      mapped_ = MapToModel(model_, raw_);
      next_ = 0;
    } else {
      filler_.Close();
      closed_ = true;
    }
  }
}

// --- ScanTrial ------------------------------------------------------------------------

ScannedTrial ScanTrial(const Model& model, FrameBlocks& blocks, const TrackingOptions& options) {
  options.Validate();
  ScannedTrial scan;
  TrackerFrame frame;
  {
    PreparedFrames frames(model, blocks, options);
    scan.ever.assign(frames.columns().num_sensors(), false);
    while (frames.Next(frame)) {
      if (scan.frames++ == 0) scan.first_time_s = frame.time_s;
      scan.last_time_s = frame.time_s;
      for (std::size_t s = 0; s < frame.samples.size(); ++s) scan.ever[s] = scan.ever[s] || frame.samples[s].valid();
    }
    scan.checked.sensor_names = frames.columns().sensor_names;
    scan.checked.kinds = frames.columns().kinds;
  }
  if (scan.frames == 0) throw InputError("the measurements hold no frames");
  // Gap filling fills only between valid samples: a sensor without data has none after it.
  for (std::size_t s = 0; s < scan.ever.size(); ++s) {
    if (!scan.ever[s]) scan.warnings.push_back(NoDataWarning(scan.checked.sensor_names[s]));
  }
  const std::size_t stride = CheckedFrameStride(scan.frames);
  PreparedFrames frames(model, blocks, options);
  for (std::size_t f = 0; frames.Next(frame); ++f) {
    if (f % stride != 0) continue;
    scan.checked.time_s.push_back(frame.time_s);
    scan.checked.samples.insert(scan.checked.samples.end(), frame.samples.begin(), frame.samples.end());
  }
  return scan;
}

}  // namespace kinefit
