// A simulated GigE Vision line-scan camera: Aravis's own fake camera (ArvGvFakeCamera), run
// in-process on loopback, whose image is the SceneRenderer's line capture of the pattern at the
// SimulatedOperator's current pose. The real Aravis backend opens it by address, so the
// simulated rig exercises the real GigE Vision path (GVCP control, GVSP stream, heartbeat).
//
// The factory starts it for `line_camera: { backend: aravis, simulated_camera: true, ... }` and
// leaves this handle in BackendContext::simulated; the daemon's simulation layer and the tests
// use it to unplug and replug the camera. No Aravis type appears here: the daemon may include
// this header (it is not a backend header).
//
// The fake camera answers discovery broadcasts and binds the GigE Vision port, so start()
// refuses unless the process is in a private network namespace whose only interface is
// loopback (`unshare -n sh -c 'ip link set lo up; exec ...'`).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "lscal/calib/core/expected.h"

namespace lscal::acquire {

class SceneRenderer;
class SimulatedOperator;
class InMemoryGpioChip;

struct SimulatedGigeCameraOptions {
  std::string address = "127.0.0.1";  // loopback address the fake camera listens on
  std::string serial = "LSCAL-SIM";    // device id is "Aravis-Fake-<serial>"
  // In-memory GPIO line wired to the camera's Line0 input (the fake has no input lines: a rising
  // edge while TriggerSource=Line0 fires one frame through the fake's trigger register).
  std::string trigger_line = "trigger";
  // Alternative GenICam file for the fake (empty: Aravis's built-in one with Mono12 and
  // Mono12Packed added to PixelFormat). tests/data/genicam/lscal-fake-line-scan.xml adds
  // TriggerSelector LineStart (an encoder on Line0: one line per rising edge of trigger_line).
  std::string genicam_file;

  Status check() const;  // the address must be 127.x.x.x
};

class SimulatedGigeCamera {
 public:
  // Starts the fake camera. `gpio` may be null (then only software and free-running triggers).
  static Expected<std::shared_ptr<SimulatedGigeCamera>> start(const SimulatedGigeCameraOptions& options,
                                                              std::shared_ptr<SceneRenderer> renderer,
                                                              std::shared_ptr<SimulatedOperator> scene_operator,
                                                              std::shared_ptr<InMemoryGpioChip> gpio);
  ~SimulatedGigeCamera();
  SimulatedGigeCamera(const SimulatedGigeCamera&) = delete;
  SimulatedGigeCamera& operator=(const SimulatedGigeCamera&) = delete;

  const SimulatedGigeCameraOptions& options() const;
  const std::string& address() const { return options().address; }

  // Fault injection. unplug() stops the fake camera (it no longer answers GVCP, the stream and
  // the heartbeat stop), as if its cable were pulled: the Aravis backend reports control lost.
  // replug() starts a fresh one on the same address, with its registers back to their defaults
  // as after a power cycle, so the backend must close, open and configure it again.
  Status unplug();
  Status replug();
  bool plugged() const;

  // Diagnostics: frames rendered into the fake's buffers, Line0 frames fired from GPIO edges,
  // edges ignored because the camera was not set to TriggerSource=Line0 (or was unplugged),
  // and the last render failure (a render inside the camera's thread cannot return an error:
  // that frame goes out black).
  uint64_t frames_rendered() const;
  uint64_t line_triggers_fired() const;
  // LineStart (a GenICam file with TriggerSelector LineStart, tests/data/genicam/): Line0 edges
  // taken as lines; a frame goes once Height of them are in.
  uint64_t lines_exposed() const;
  // One of the fake's 32-bit registers as the camera holds it (tests read back what the backend
  // set); nullopt when unplugged or outside its memory.
  std::optional<uint32_t> read_register(uint32_t address) const;
  uint64_t line_triggers_ignored() const;
  std::optional<Error> last_render_error() const;

  struct Impl;

 private:
  explicit SimulatedGigeCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// ok() when every network interface of this process's namespace is a loopback interface and one
// is up; otherwise an error, prefixed with `who`, that says how to run in a private namespace.
Status check_private_loopback_network(const std::string& who);

}  // namespace lscal::acquire
