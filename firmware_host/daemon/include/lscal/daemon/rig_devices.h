// The rig's devices, built by acquire's factory from the config's `devices` block, opened,
// configured and streaming; and the simulated rig's truth (its scene is acquire's
// CalibSceneRenderer over lscal/calib/simulate/render.h, at the simulated operator's pose).
#pragma once

#include <memory>
#include <string>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scan_scene_renderer.h"
#include "lscal/acquire/scene_renderer.h"
#include "lscal/acquire/stereo_capture.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/simulate/render.h"
#include "lscal/calib/simulate/render_scan.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/simulate/simulation.h"
#include "lscal/daemon/config.h"

namespace lscal::daemon {

// The simulated truth: paper_rig() with the config's line-camera truth and the config's pattern.
SimulatedRig simulated_truth(const SimulationConfig& simulation, const Pattern& pattern);

// The simulated conveyor's scene (acquire's ConveyorRenderer): the paper scan scene
// (render_scan.h: a 9 x 6 chessboard of 20 mm squares about 1 m away, crossing the view plane at
// the middle of scan.lines) on the truth's cameras, moving at simulation.conveyor_speed_mm_per_s
// along conveyor_direction, its lines at scan.line_rate_hz and its frames at scan's trigger lines.
ScanScene conveyor_scene(const SimulatedRig& truth, const SimulationConfig& simulation, const ScanConfig& scan);

// The simulated rig's moving target (acquire's ConveyorRenderer): conveyor_scene() over `still`
// (the calibration poses' scene); for an encoder scan (scan.line_clock encoder) on the simulated
// line camera, each scan runs a new belt (acquire/simulated_conveyor.h) at
// simulation.conveyor_speed_mm_per_s +- conveyor_speed_variation whose encoder, one pulse per
// scan.encoder.um_per_tick of travel, drives the in-memory line devices.line_camera.encoder_line.
std::shared_ptr<acquire::ConveyorRenderer> simulated_conveyor(const DaemonConfig& config, const SimulatedRig& truth,
                                                              std::shared_ptr<acquire::SceneRenderer> still,
                                                              const std::shared_ptr<acquire::InMemoryGpioChip>& gpio);

// The rig file a simulated rig starts from: the truth's frame camera (calibrated beforehand in a
// real rig too), the line camera's sensor size and nominal f, v0 -- no line-scan calibration yet.
RigFile simulated_rig_file(const SimulatedRig& truth, const std::string& rig_id);

class RigDevices {
 public:
  // Makes every device through the factory, opens and configures the cameras (settings of their
  // blocks) and starts streaming. Errors name the device.
  static Expected<std::unique_ptr<RigDevices>> open(const acquire::RigConfig& config,
                                                    const acquire::BackendContext& context,
                                                    const acquire::StereoCaptureOptions& stereo);
  ~RigDevices();
  RigDevices(const RigDevices&) = delete;
  RigDevices& operator=(const RigDevices&) = delete;

  // One trigger pulse -> one stereo pair (acquire/stereo_capture.h).
  Expected<acquire::StereoPair> capture();

  // One scan (acquire/scan_recorder.h) into `writer`: both cameras stopped, the line camera
  // reconfigured to stream as `scan` says (ScanConfig::line_camera: free running at
  // scan.line_rate_hz, or LineStart on the encoder's input; the writer's clock must be its
  // scan_line_clock()), the frame camera triggered by the trigger output every
  // options.trigger_every lines; then the
  // capture configuration restored and both streaming again (a new stereo capture: frame ids
  // restart). Errors: a frame camera that is not externally triggered, a device that refuses
  // (kUnavailable: lost), no line buffer within the timeout. `restored` says whether the
  // capture configuration is back (else the devices need reopening).
  Expected<acquire::ScanRecordResult> record_scan(ScanWriter& writer, const acquire::ScanRecordOptions& options,
                                                  const ScanConfig& scan, bool& restored);
  // The line camera's configuration during such a scan (from the capture configuration).
  acquire::LineScanConfig scan_line_camera(const ScanConfig& scan) const { return scan.line_camera(line_config_); }

  const acquire::StereoStats& stats() const { return stereo_->stats(); }
  acquire::StatusLed& led() { return *led_; }
  acquire::ButtonInput& button() { return *button_; }
  const acquire::LineScanConfig& line_config() const { return line_config_; }
  const acquire::FrameCameraConfig& frame_config() const { return frame_config_; }
  std::string line_camera_name() const { return line_->name(); }
  std::string frame_camera_name() const { return frame_->name(); }

 private:
  RigDevices() = default;
  std::unique_ptr<acquire::LineScanCameraDevice> line_;
  std::unique_ptr<acquire::FrameCameraDevice> frame_;
  std::unique_ptr<acquire::TriggerOutput> trigger_;
  std::unique_ptr<acquire::ButtonInput> button_;
  std::unique_ptr<acquire::StatusLed> led_;
  std::unique_ptr<acquire::StereoCapture> stereo_;
  acquire::LineScanConfig line_config_;
  acquire::FrameCameraConfig frame_config_;
  acquire::StereoCaptureOptions stereo_options_;
};

}  // namespace lscal::daemon
