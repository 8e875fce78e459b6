// Picks the backend of each device from the rig configuration. The daemon and the tools include
// only this header and the device interfaces, never a backend's header.
//
// Rig configuration (YAML), one block per device; `backend` picks the implementation and the
// other keys are that backend's settings (docs/acquire.md lists them):
//
//   line_camera:  { backend: aravis, address: 192.168.10.2, width: 2048, lines_per_capture: 64,
//                   pixel_format: Mono12, trigger: Line0 }
//   frame_camera: { backend: v4l2, device: /dev/video0, width: 1280, height: 720, pixel_format: YUYV }
//   trigger:      { backend: gpiod, chip: gpiochip0, offset: 3, pulse_width_us: 100 }
//   button:       { backend: gpiod, line: CAPTURE_BUTTON, active_low: true, debounce_ms: 20 }
//   status_led:   { backend: gpiod, chip: gpiochip0, offset: 5 }
//
// Backends: line_camera {aravis (optionally on a simulated GigE camera), simulated, replay}; frame_camera {v4l2, simulated, replay};
// trigger, button, status_led {gpiod, in_memory}.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "lscal/acquire/button_input.h"
#include "lscal/acquire/frame_camera_device.h"
#include "lscal/acquire/line_scan_camera_device.h"
#include "lscal/acquire/settings.h"
#include "lscal/acquire/status_led.h"
#include "lscal/acquire/trigger_output.h"

namespace lscal::acquire {

class SceneRenderer;
class SimulatedOperator;
class InMemoryGpioChip;
class ReplaySource;
class ScanReplaySource;
class SimulatedGigeCamera;

struct BackendSpec {
  std::string role;      // "line_camera", "frame_camera", "trigger", "button", "status_led"
  std::string backend;   // e.g. "aravis"
  Settings settings;     // the block's other keys; context "role (backend)"
};

struct RigConfig {
  BackendSpec line_camera;
  BackendSpec frame_camera;
  BackendSpec trigger;
  BackendSpec button;
  BackendSpec status_led;
};

// Parses the YAML text / file. Every block is required; errors name the file and the key.
Expected<RigConfig> parse_rig_config(const std::string& yaml_text, const std::string& source_name);
Expected<RigConfig> load_rig_config(const std::filesystem::path& path);

// Objects the simulated, replay and in-memory backends share (one rig = one context).
struct BackendContext {
  std::shared_ptr<SceneRenderer> renderer;
  std::shared_ptr<SimulatedOperator> scene_operator;
  std::shared_ptr<InMemoryGpioChip> gpio;
  std::shared_ptr<ReplaySource> replay;
  // Set: the replay cameras replay this recorded scan instead of `replay`'s poses (scan_replay.h).
  std::shared_ptr<ScanReplaySource> scan_replay = nullptr;
  // Fault-injection handles of simulated hardware that the factory starts, shared by every copy
  // of the context: make_line_scan_camera() leaves the simulated GigE camera here (line_camera
  // `backend: aravis` + `simulated_camera: true`) and reuses it when the device is made again.
  struct Simulated {
    std::shared_ptr<SimulatedGigeCamera> line_camera;
  };
  std::shared_ptr<Simulated> simulated = std::make_shared<Simulated>();
};

// `backend: aravis` with `simulated_camera: true`: the simulated GigE camera, which listens to the
// in-memory GPIO chip (trigger_line on its Line0, encoder_line on its Line1) as `backend:
// simulated` does. A malformed simulated_camera is not one (the factory reports it).
bool is_simulated_gige_camera(const BackendSpec& spec);

// The backends this build has, e.g. {"aravis", "simulated", "replay"} for line cameras.
std::vector<std::string> available_backends(const std::string& role);

Expected<std::unique_ptr<LineScanCameraDevice>> make_line_scan_camera(const BackendSpec& spec,
                                                                      const BackendContext& context = {});
Expected<std::unique_ptr<FrameCameraDevice>> make_frame_camera(const BackendSpec& spec,
                                                               const BackendContext& context = {});
Expected<std::unique_ptr<TriggerOutput>> make_trigger_output(const BackendSpec& spec,
                                                             const BackendContext& context = {});
Expected<std::unique_ptr<ButtonInput>> make_button_input(const BackendSpec& spec,
                                                         const BackendContext& context = {});
Expected<std::unique_ptr<StatusLed>> make_status_led(const BackendSpec& spec, const BackendContext& context = {});

}  // namespace lscal::acquire
