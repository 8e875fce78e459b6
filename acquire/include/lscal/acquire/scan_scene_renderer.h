// The simulated rig's moving target (a conveyor): a scan rendered by the calibration core's scan
// renderer (lscal/calib/simulate/render_scan.h, issue 13) once, served to the simulated line
// camera capture by capture and to the simulated frame camera trigger by trigger
// (SceneRenderer::moving_lines / moving_frame). Lines past the rendered scan are the last line
// (the belt runs on, empty of new target).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "lscal/acquire/scene_renderer.h"
#include "lscal/calib/simulate/render_scan.h"

namespace lscal::acquire {

class ScanSceneRenderer final : public SceneRenderer {
 public:
  // Renders the whole scan now (errors: the scene's or the renderer's).
  static Expected<std::shared_ptr<ScanSceneRenderer>> create(const ScanScene& scene, const ScanRenderOptions& options);

  Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) override;
  Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) override;
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override;
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override;

  const ScanScene& scene() const { return scene_; }
  const RenderedScan& scan() const { return scan_; }
  // The frame camera's image of the target at scan line `line` (fractional): the nearest trigger
  // frame warped by the homography of the target's plane between the two poses (the target only
  // translates; exact for the pinhole frame camera of the simulated rigs, but for the resampling:
  // a few ms for 1600 x 1200, where rendering takes ~0.2 s).
  Expected<cv::Mat> frame_at_line(double line) const;
  // A frame of the scene's size and depth with nothing on it (shared: not to be written).
  cv::Mat black_frame() const;

 private:
  ScanSceneRenderer(ScanScene scene, const ScanRenderOptions& options, RenderedScan scan)
      : scene_(std::move(scene)),
        scan_(std::move(scan)),
        black_(cv::Mat::zeros(scene_.frame_camera.height, scene_.frame_camera.width, options.image.bit_depth == 8 ? CV_8UC1 : CV_16UC1)) {}
  const ScanScene scene_;
  const RenderedScan scan_;
  const cv::Mat black_;
};

// The simulated rig with a conveyor (lscald's scan mode): the still scene of `still` (the
// calibration poses the operator holds) except while a scan runs. begin_scan() renders the
// conveyor's scene (on first use; every scan sees the same scene) and from then on the line
// camera's captures are the scan's consecutive lines in the order the cameras ask for them (the
// belt moves on whether or not the host receives a buffer, so a lost buffer is a gap in the
// recorded scan, as on a rig), and the k-th frame asked for is the scene's k-th trigger frame;
// end_scan() returns to the still scene. Thread-safe (the cameras render on their own threads).
//
// A frame camera that streams (no trigger input, external_trigger false) sees the target where the
// belt has carried it at each frame's exposure: at the scan line u interpolated between the line
// camera's captures exposed before and after it, capture k's last line L_k exposed at t_k (the
// monotonic clock): the exposure time the simulated line camera gives it (lines_at), or, from a
// camera that gives none (the fake GigE camera free running), the instant it asked for the capture
// (it sends the buffer once its last line is read out). The frame waits (up to 100 ms) for the
// capture after its exposure, as a camera's readout takes time; past the scan's last capture it is
// extrapolated at the line rate. Such a
// frame is rendered (streamed_frame_at) when u is within streamed_window_lines of a trigger line —
// the frames a pulse can be paired with — and is black otherwise, so the stream stays cheap; before
// the scan's first line it is black too. A frame paired with line L then shows the target at u, not
// at L: the pairing's skew is in the recorded scan, as on a rig.
// With a belt (simulated_conveyor.h: a speed that varies, an encoder on an in-memory line), each
// begin_scan() makes a new belt and starts it, end_scan() stops it, and the line camera's lines are
// the rows the belt shows at their exposure times (lines_at), counted from the first line exposed
// in the scan (row 0; rows |V| of the scene apart): a camera line-triggered by the belt's encoder
// (LineStart, one line per encoder_divider pulses of |V| / encoder_divider each) records the
// scene's rows one for one whatever the speed, and the k-th frame is still the scene's k-th.
class SimulatedConveyor;
class ConveyorRenderer final : public SceneRenderer {
 public:
  using BeltFactory = std::function<Expected<std::shared_ptr<SimulatedConveyor>>()>;
  ConveyorRenderer(std::shared_ptr<SceneRenderer> still, ScanScene scene, ScanRenderOptions options, BeltFactory belt = {})
      : still_(std::move(still)), scene_(std::move(scene)), options_(std::move(options)), make_belt_(std::move(belt)) {}

  Status begin_scan();  // errors: the scene's, the renderer's or the belt's
  void end_scan();
  bool scanning() const;
  const ScanScene& scene() const { return scene_; }
  // The rendered scan (nullptr before the first begin_scan()).
  std::shared_ptr<const ScanSceneRenderer> rendered() const;
  // The belt of the current or last scan (nullptr: none).
  std::shared_ptr<const SimulatedConveyor> belt() const;

  Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) override;
  Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) override;
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override;
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override;
  std::optional<Expected<cv::Mat>> streamed_frame_at(int64_t exposure_ns) override;
  // Lines either side of a trigger line within which a streamed frame is rendered (default: a
  // quarter of trigger_every).
  void set_streamed_window_lines(double lines);
  std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& exposure_ns) override;

 private:
  const std::shared_ptr<SceneRenderer> still_;
  const ScanScene scene_;
  const ScanRenderOptions options_;
  const BeltFactory make_belt_;
  mutable std::mutex mutex_;
  std::shared_ptr<ScanSceneRenderer> conveyor_;
  std::shared_ptr<SimulatedConveyor> belt_;
  std::optional<double> first_line_m_;  // the belt's travel at the scan's first line
  bool scanning_ = false;
  uint64_t next_capture_ = 1, next_frame_ = 1;
  // (last line, its exposure in monotonic ns) of the recent captures, oldest first; a streamed frame
  // waits (clock_wake_) for the capture exposed after it.
  std::deque<std::pair<int64_t, int64_t>> line_clock_;
  std::condition_variable clock_wake_;
  void add_line_clock_locked(int64_t last_line, int64_t exposure_ns);
  double streamed_window_lines_ = -1;                      // < 0: trigger_every / 4
};

}  // namespace lscal::acquire
