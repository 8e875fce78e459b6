// What the simulated cameras see: an injected renderer (the physically based one of
// lscal/calib/simulate/render.h plugs in through an adapter) and a simulated operator who holds the
// pattern at one pose of a list and moves on when asked.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/rigid.h"

namespace lscal::acquire {

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;
  // A line-scan capture of `lines` identical lines (the pattern does not move during one
  // capture): CV_8UC1 or CV_16UC1, `lines` rows.
  virtual Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) = 0;
  virtual Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) = 0;

  // A moving target (a conveyor, scan_scene_renderer.h): the line camera's capture number
  // `sequence` (1-based since start) of `lines` lines is scan lines [(sequence - 1) * lines,
  // sequence * lines), and the frame camera's k-th triggered frame the target at the scene's k-th
  // trigger line. A static scene has none (nullopt, the default): the cameras render the held pose.
  virtual std::optional<Expected<cv::Mat>> moving_lines(uint64_t /*sequence*/, int /*lines*/) { return std::nullopt; }
  virtual std::optional<Expected<cv::Mat>> moving_frame(uint64_t /*trigger_sequence*/) { return std::nullopt; }
  // A target whose position is a function of time (a belt at a varying speed, BeltScanRenderer):
  // the lines the camera exposed at these instants (monotonic ns), one row each. Asked before
  // moving_lines(); none (nullopt) by default.
  virtual std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& /*exposure_ns*/) { return std::nullopt; }
  // A frame camera that streams (no trigger input: external_trigger false) past a moving target:
  // the frame it exposed at this instant (monotonic ns). Asked before moving_frame(); none
  // (nullopt) by default.
  virtual std::optional<Expected<cv::Mat>> streamed_frame_at(int64_t /*exposure_ns*/) { return std::nullopt; }
};

// Thread-safe: cameras read the pose from their delivery threads while the test or the daemon's
// guidance advances it.
class SimulatedOperator {
 public:
  explicit SimulatedOperator(std::vector<Rigid3d> frame_from_pattern);
  Rigid3d pose() const;
  size_t pose_index() const;
  size_t pose_count() const { return poses_.size(); }
  // Moves to the next pose of the list; false (and stays) after the last one.
  bool advance();
  // Holds `frame_from_pattern` instead (an operator following the guidance); the list position
  // is kept, so advance() goes on with the list's next pose.
  void present(const Rigid3d& frame_from_pattern);

 private:
  const std::vector<Rigid3d> poses_;
  mutable std::mutex mutex_;
  size_t index_ = 0;
  Rigid3d held_;
};

}  // namespace lscal::acquire
