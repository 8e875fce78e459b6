#include "lscal/acquire/scene_renderer.h"

#include <cassert>

namespace lscal::acquire {

SimulatedOperator::SimulatedOperator(std::vector<Rigid3d> frame_from_pattern) : poses_(std::move(frame_from_pattern)) {
  assert(!poses_.empty());
  held_ = poses_.front();
}

Rigid3d SimulatedOperator::pose() const {
  std::lock_guard lock(mutex_);
  return held_;
}

size_t SimulatedOperator::pose_index() const {
  std::lock_guard lock(mutex_);
  return index_;
}

bool SimulatedOperator::advance() {
  std::lock_guard lock(mutex_);
  if (index_ + 1 >= poses_.size()) return false;
  ++index_;
  held_ = poses_[index_];
  return true;
}

void SimulatedOperator::present(const Rigid3d& frame_from_pattern) {
  std::lock_guard lock(mutex_);
  held_ = frame_from_pattern;
}

}  // namespace lscal::acquire
