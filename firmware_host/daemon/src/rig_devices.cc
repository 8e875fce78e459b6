#include "lscal/daemon/rig_devices.h"

#include <set>
#include <vector>

#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/simulated_conveyor.h"
#include "lscal/acquire/trigger_output.h"

namespace lscal::daemon {
namespace {

// A simulated camera on a rig whose trigger output is a real GPIO line (e.g. gpio-sim in the VM
// test): the simulated camera's trigger input is an in-memory line, so the pulse is driven on
// both, as the harness wire from the trigger output to both cameras would carry it.
class WiredTriggerOutput final : public acquire::TriggerOutput {
 public:
  WiredTriggerOutput(std::unique_ptr<acquire::TriggerOutput> real,
                     std::vector<std::shared_ptr<acquire::InMemoryGpioLine>> wires)
      : TriggerOutput(real->name(), std::chrono::microseconds(0)), real_(std::move(real)), wires_(std::move(wires)) {}

 protected:
  Status do_open() override { return real_->open(); }
  Status do_set_active(bool active) override {
    for (auto& wire : wires_) wire->set_level(active);
    if (!active) return Status::ok();
    // The real line's pulse (its own width); the wire falls when the outer pulse ends.
    auto p = real_->pulse();
    if (!p) return p.error();
    return Status::ok();
  }
  Status do_close() override { return real_->close(); }

 private:
  std::unique_ptr<acquire::TriggerOutput> real_;
  std::vector<std::shared_ptr<acquire::InMemoryGpioLine>> wires_;
};

}  // namespace

SimulatedRig simulated_truth(const SimulationConfig& simulation, const Pattern& pattern) {
  SimulatedRig rig = paper_rig();
  rig.pattern = pattern;
  rig.line_camera.intrinsics.f = simulation.line_f_px;
  rig.line_camera.intrinsics.v0 = simulation.line_v0_px;
  rig.line_camera.intrinsics.distortion = LineDistortion::kPaperK;
  rig.line_camera.intrinsics.k = {0.0, simulation.line_k1, 0.0, 0.0};
  return rig;
}

ScanScene conveyor_scene(const SimulatedRig& truth, const SimulationConfig& simulation, const ScanConfig& scan) {
  const Eigen::Vector3d direction(simulation.conveyor_direction[0], simulation.conveyor_direction[1], simulation.conveyor_direction[2]);
  const bool encoder = scan.line_clock == ScanConfig::LineClock::kEncoder;
  const double metres_per_line = encoder ? scan.encoder.um_per_tick * 1e-6 * scan.encoder.divider
                                         : simulation.conveyor_speed_mm_per_s * 1e-3 / scan.line_rate_hz;
  ScanScene s = paper_scan_scene(ScanTargetKind::kChessboard, scan.lines, metres_per_line * direction.normalized(), 1);
  s.geometry.intrinsics = truth.line_camera.intrinsics;
  s.frame_camera = truth.frame_camera;
  s.line_from_frame = truth.line_camera.line_from_frame;
  if (encoder) {
    s.clock.kind = LineClock::Kind::kEncoder;
    s.clock.metres_per_tick = scan.encoder.um_per_tick * 1e-6;
    s.clock.encoder_divider = scan.encoder.divider;
  } else {
    s.clock.kind = LineClock::Kind::kTime;
    s.clock.line_rate_hz = scan.line_rate_hz;
  }
  s.trigger_every = scan.trigger_every;
  s.first_trigger = scan.first_trigger;
  return s;
}

std::shared_ptr<acquire::ConveyorRenderer> simulated_conveyor(const DaemonConfig& config, const SimulatedRig& truth,
                                                              std::shared_ptr<acquire::SceneRenderer> still,
                                                              const std::shared_ptr<acquire::InMemoryGpioChip>& gpio) {
  const ScanScene scene = conveyor_scene(truth, config.simulation, config.scan);
  ScanRenderOptions scan_render;
  scan_render.image = config.simulation.render;
  acquire::ConveyorRenderer::BeltFactory belt;
  // The belt's encoder drives the in-memory line the simulated line camera counts: acquire's
  // simulated camera's encoder_line, or the simulated GigE camera's Line1 (encoder_line).
  const acquire::BackendSpec& line = config.devices.line_camera;
  const bool simulated_line = line.backend == "simulated" || acquire::is_simulated_gige_camera(line);
  if (config.scan.line_clock == ScanConfig::LineClock::kEncoder && simulated_line && gpio) {
    acquire::BeltMotion motion;
    motion.speed_m_per_s = config.simulation.conveyor_speed_mm_per_s * 1e-3;
    motion.variation = config.simulation.conveyor_speed_variation;
    motion.period_s = config.simulation.conveyor_variation_period_s;
    belt = [motion, encoder = gpio->line(line.settings.string_or("encoder_line", "encoder")),
            metres_per_tick = scene.clock.metres_per_tick]() { return acquire::SimulatedConveyor::create(motion, encoder, metres_per_tick); };
  }
  return std::make_shared<acquire::ConveyorRenderer>(std::move(still), scene, scan_render, std::move(belt));
}

RigFile simulated_rig_file(const SimulatedRig& truth, const std::string& rig_id) {
  RigFile rig;
  rig.rig_id = rig_id;
  rig.frame_camera = truth.frame_camera;
  rig.frame_camera_id = "simulated";
  rig.line_sensor_pixels = truth.line_camera.intrinsics.sensor_pixels;
  rig.line_camera_id = "simulated";
  return rig;
}

Expected<std::unique_ptr<RigDevices>> RigDevices::open(const acquire::RigConfig& config,
                                                       const acquire::BackendContext& context,
                                                       const acquire::StereoCaptureOptions& stereo) {
  std::unique_ptr<RigDevices> d(new RigDevices());
  auto line = acquire::make_line_scan_camera(config.line_camera, context);
  if (!line) return line.error();
  d->line_ = std::move(*line);
  auto frame = acquire::make_frame_camera(config.frame_camera, context);
  if (!frame) return frame.error();
  d->frame_ = std::move(*frame);
  auto trigger = acquire::make_trigger_output(config.trigger, context);
  if (!trigger) return trigger.error();
  d->trigger_ = std::move(*trigger);
  // Simulated cameras listen to an in-memory line; a real trigger output is wired to it too.
  if (config.trigger.backend != "in_memory" && context.gpio) {
    std::set<std::string> lines;
    for (const acquire::BackendSpec* camera : {&config.line_camera, &config.frame_camera}) {
      if (camera->backend == "simulated" || acquire::is_simulated_gige_camera(*camera))
        lines.insert(camera->settings.string_or("trigger_line", "trigger"));
    }
    std::vector<std::shared_ptr<acquire::InMemoryGpioLine>> wires;
    for (const auto& name : lines) wires.push_back(context.gpio->line(name));
    if (!wires.empty()) d->trigger_ = std::make_unique<WiredTriggerOutput>(std::move(d->trigger_), std::move(wires));
  }
  auto button = acquire::make_button_input(config.button, context);
  if (!button) return button.error();
  d->button_ = std::move(*button);
  auto led = acquire::make_status_led(config.status_led, context);
  if (!led) return led.error();
  d->led_ = std::move(*led);

  auto line_config = acquire::LineScanConfig::from_settings(config.line_camera.settings);
  if (!line_config) return line_config.error();
  d->line_config_ = *line_config;
  auto frame_config = acquire::FrameCameraConfig::from_settings(config.frame_camera.settings);
  if (!frame_config) return frame_config.error();
  d->frame_config_ = *frame_config;

  for (Status s : {d->led_->open(), d->trigger_->open(), d->line_->open(), d->frame_->open()})
    if (!s) return s.error();
  if (Status s = d->line_->configure(d->line_config_); !s) return s.error();
  if (Status s = d->frame_->configure(d->frame_config_); !s) return s.error();
  if (d->frame_->negotiated()) d->frame_config_ = *d->frame_->negotiated();
  if (Status s = d->line_->start(); !s) return s.error();
  if (Status s = d->frame_->start(); !s) return s.error();
  if (Status s = d->button_->open(); !s) return s.error();
  // A software-triggered line camera runs without the trigger output (and a free-running frame).
  acquire::TriggerOutput* pulse = d->line_config_.trigger == acquire::TriggerSource::kSoftware ? nullptr : d->trigger_.get();
  d->stereo_ = std::make_unique<acquire::StereoCapture>(*d->line_, *d->frame_, pulse, stereo);
  d->stereo_options_ = stereo;
  return d;
}

RigDevices::~RigDevices() {
  stereo_.reset();
  // Closing can fail only on a device that is already gone; nothing is left to do then.
  if (button_) (void)button_->close();
  if (line_) (void)line_->close();
  if (frame_) (void)frame_->close();
  if (trigger_) (void)trigger_->close();
  if (led_) (void)led_->close();
}

Expected<acquire::StereoPair> RigDevices::capture() {
  if (!stereo_) return Error(ErrorCode::kUnavailable, "the cameras' capture configuration was not restored after a scan");
  return stereo_->capture();
}

Expected<acquire::ScanRecordResult> RigDevices::record_scan(ScanWriter& writer, const acquire::ScanRecordOptions& options,
                                                            const ScanConfig& scan, bool& restored) {
  restored = true;
  // A frame camera that runs free (external_trigger: false, e.g. V4L2) streams through the scan:
  // acquire's record_scan pairs each pulse with the frame nearest it in time (max_frame_skew).
  if (scan.line_clock == ScanConfig::LineClock::kFreeRunning && !(scan.line_rate_hz > 0))
    return Error(ErrorCode::kInvalidArgument, "scan: line_rate_hz must be > 0");
  // Free running at the line rate, or LineStart on the encoder's input (ScanConfig::line_camera).
  const acquire::LineScanConfig scan_config = scan_line_camera(scan);
  stereo_.reset();  // it holds the cameras' sequence state
  restored = false;
  (void)line_->stop();
  (void)frame_->stop();
  Expected<acquire::ScanRecordResult> result = Error(ErrorCode::kInternal, "scan: not recorded");
  if (Status s = line_->configure(scan_config); !s) result = s.error().with_context("scan: configuring the line camera to stream");
  else result = acquire::record_scan(*line_, *frame_, *trigger_, writer, options);
  // The capture configuration again, whatever happened (record_scan stopped both cameras).
  (void)line_->stop();
  (void)frame_->stop();
  // The cameras restart their trigger counts; the trigger output's goes on (the scan's pulses).
  const uint64_t pulses_so_far = trigger_->pulses();
  Status back = line_->configure(line_config_);
  if (back) back = line_->start();
  if (back) back = frame_->start();
  if (!back) return back.error().with_context("after the scan: restoring the capture configuration");
  acquire::TriggerOutput* pulse = line_config_.trigger == acquire::TriggerSource::kSoftware ? nullptr : trigger_.get();
  stereo_ = std::make_unique<acquire::StereoCapture>(*line_, *frame_, pulse, stereo_options_, pulses_so_far);
  restored = true;
  return result;
}

}  // namespace lscal::daemon
