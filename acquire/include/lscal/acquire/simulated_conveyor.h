// A simulated conveyor whose belt speed varies, with an encoder on its shaft (issue 14): the
// encoder's pulses, on an in-memory GPIO line, trigger each line of a line-scan camera set to
// TriggerSelector=LineStart (SimLineScanCamera), so its lines are equally spaced in distance
// whatever the speed, while a free-running camera's lines are equally spaced in time.
//
// The belt: position x(t) = v (tau + a T / (2 pi) (cos(2 pi tau / T) - 1)), tau = t - t0 since
// start(), i.e. speed v (1 - a sin(2 pi tau / T)): it varies by +-a around v with period T and
// never exceeds v tau. The encoder's edge m (0-based) comes when the belt has travelled
// m x metres_per_tick; a thread drives the line like hardware, and an edge its thread is late for
// still carries the instant it was due (InMemoryGpioLine::set_level(level, time)), so a loaded
// host delays the pulses' delivery, never their positions.
//
// BeltScanRenderer: what the cameras see on that belt: a scan rendered once at constant motion
// (ScanSceneRenderer, row u = the target after u x metres_per_row of travel) sampled at the belt's
// position at each line's exposure time (lines_at: row round(x(t) / metres_per_row), clamped to the
// scan). Rows are not re-integrated over a line period at the momentary speed: a free-running line
// is the nearest row of the constant-motion render. The frame camera's k-th frame is the scene's
// k-th trigger frame (the target at row first_trigger + k trigger_every).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_scene_renderer.h"

namespace lscal::acquire {

struct BeltMotion {
  double speed_m_per_s = 0.8;  // v: the mean speed
  double variation = 0.0;      // a: relative amplitude of the speed's variation, in [0, 1)
  double period_s = 1.0;       // T

  Status check() const;
  double position_m(double tau_s) const;  // travel after tau_s seconds (0 before the start)
  double time_at(double position_m) const;  // its inverse (seconds since the start)
  double speed_at(double tau_s) const;
};

class SimulatedConveyor {
 public:
  // `encoder`: the line the encoder drives (none: a belt without encoder); metres_per_tick > 0 with it.
  static Expected<std::shared_ptr<SimulatedConveyor>> create(BeltMotion motion, std::shared_ptr<InMemoryGpioLine> encoder = {},
                                                             double metres_per_tick = 0);
  ~SimulatedConveyor();
  SimulatedConveyor(const SimulatedConveyor&) = delete;
  SimulatedConveyor& operator=(const SimulatedConveyor&) = delete;

  // Starts the belt now (and the encoder's thread); a second call is ignored.
  void start();
  // Stops the encoder's thread (the belt's position stays a function of time).
  void stop();
  bool started() const { return start_ns_.load() != 0; }
  // Travel since start() at monotonic time t_ns (0 before it).
  double position_m(int64_t t_ns) const;
  uint64_t ticks() const { return ticks_.load(); }  // encoder edges driven so far
  const BeltMotion& motion() const { return motion_; }
  int64_t start_ns() const { return start_ns_.load(); }

 private:
  SimulatedConveyor(BeltMotion motion, std::shared_ptr<InMemoryGpioLine> encoder, double metres_per_tick)
      : motion_(motion), encoder_(std::move(encoder)), metres_per_tick_(metres_per_tick) {}
  void run_encoder();

  const BeltMotion motion_;
  const std::shared_ptr<InMemoryGpioLine> encoder_;
  const double metres_per_tick_;
  std::atomic<int64_t> start_ns_{0};
  std::atomic<uint64_t> ticks_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

class BeltScanRenderer final : public SceneRenderer {
 public:
  // metres_per_row: the render's travel per row (|V| of its scene).
  BeltScanRenderer(std::shared_ptr<ScanSceneRenderer> scan, std::shared_ptr<const SimulatedConveyor> belt, double metres_per_row)
      : scan_(std::move(scan)), belt_(std::move(belt)), metres_per_row_(metres_per_row) {}

  Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) override { return scan_->render_line(frame_from_pattern, lines); }
  Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) override { return scan_->render_frame(frame_from_pattern); }
  std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& exposure_ns) override;
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override { return scan_->moving_frame(trigger_sequence); }

  // The render's row the belt shows at monotonic time t_ns (unclamped, may be fractional).
  double row_at(int64_t t_ns) const { return belt_->position_m(t_ns) / metres_per_row_; }

 private:
  const std::shared_ptr<ScanSceneRenderer> scan_;
  const std::shared_ptr<const SimulatedConveyor> belt_;
  const double metres_per_row_;
};

}  // namespace lscal::acquire
