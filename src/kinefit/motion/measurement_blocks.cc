#include "kinefit/motion/measurement_blocks.h"

#include "kinefit/common/error.h"
#include "kinefit/motion/filter.h"

namespace kinefit {

namespace {

class MappedBlocks final : public FrameBlocks {
 public:
  MappedBlocks(std::unique_ptr<FrameBlocks> raw, SensorMap map)
      : raw_(std::move(raw)), map_(std::move(map)), sensors_(ApplySensorMap(map_, raw_->sensors())) {}
  const Measurements& sensors() const override { return sensors_; }
  bool Next(Measurements& block) override {
    if (!raw_->Next(raw_block_)) return false;
    block = ApplySensorMap(map_, raw_block_);
    return true;
  }
  void Rewind() override { raw_->Rewind(); }
  std::vector<std::string> Warnings() const override { return raw_->Warnings(); }

 private:
  std::unique_ptr<FrameBlocks> raw_;
  SensorMap map_;
  Measurements sensors_, raw_block_;
};

class CroppedBlocks final : public FrameBlocks {
 public:
  CroppedBlocks(std::unique_ptr<FrameBlocks> raw, double t0_s, double t1_s) : raw_(std::move(raw)), t0_s_(t0_s), t1_s_(t1_s) {
    // CropToTimeRange's check of the range, and its events.
    sensors_ = CropToTimeRange(raw_->sensors(), t0_s_, t1_s_, /*allow_empty=*/true);
  }
  const Measurements& sensors() const override { return sensors_; }
  bool Next(Measurements& block) override {
    for (;;) {
      if (!raw_->Next(raw_block_)) {
        if (frames_ == 0) {  // CropToTimeRange's error, given the trial's first and last frames
          Measurements span;
          if (seen_ > 0) span.time_s = {first_s_, last_s_};
          CropToTimeRange(span, t0_s_, t1_s_);
        }
        return false;
      }
      if (raw_block_.num_frames() == 0) continue;
      if (seen_ == 0) first_s_ = raw_block_.time_s.front();
      last_s_ = raw_block_.time_s.back();
      seen_ += raw_block_.num_frames();
      block = CropToTimeRange(raw_block_, t0_s_, t1_s_, /*allow_empty=*/true);
      if (block.num_frames() == 0) continue;
      frames_ += block.num_frames();
      return true;
    }
  }
  void Rewind() override {
    raw_->Rewind();
    frames_ = seen_ = 0;
  }
  std::vector<std::string> Warnings() const override { return raw_->Warnings(); }

 private:
  std::unique_ptr<FrameBlocks> raw_;
  double t0_s_, t1_s_;
  Measurements sensors_, raw_block_;
  std::size_t frames_ = 0, seen_ = 0;
  double first_s_ = 0.0, last_s_ = 0.0;
};

}  // namespace

bool MapAppliesPerBlock(const SensorMap& map, const Model& model) {
  for (const SensorMapEntry& e : map.sensors) {
    if (e.source == MapSource::kCluster) return false;
    if (model.sensors().empty() && e.placement != Placement::kGiven) return false;
  }
  return true;
}

std::unique_ptr<FrameBlocks> MapBlocks(std::unique_ptr<FrameBlocks> raw, SensorMap map) {
  return std::make_unique<MappedBlocks>(std::move(raw), std::move(map));
}

std::unique_ptr<FrameBlocks> CropBlocks(std::unique_ptr<FrameBlocks> raw, double t0_s, double t1_s) {
  return std::make_unique<CroppedBlocks>(std::move(raw), t0_s, t1_s);
}

}  // namespace kinefit
