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
  // The camera's inputs, in-memory GPIO lines (the fake has no electrical input: a rising edge is
  // taken by the trigger whose TriggerSource is that input). Line0: the capture trigger, wired to
  // the rig's trigger output; Line1: the encoder (the simulated belt's). Line2 has nothing wired.
  std::string trigger_line = "trigger";
  std::string encoder_line = "encoder";
  // GenICam file the fake serves; empty: lscal's (simulated_gige_genicam_file(): FrameStart and
  // LineStart with their own source and TriggerDivider, Mono8/Mono12/Mono12Packed/Mono16).
  std::string genicam_file;

  Status check() const;  // the address must be 127.x.x.x, the two inputs different lines
};

// lscal's GenICam file for the fake (acquire/genicam/lscal-fake-line-scan.xml): the installed
// copy (share/lscal/genicam/ under the install prefix), else the source tree's (a build tree);
// an error naming both when neither is readable.
Expected<std::string> simulated_gige_genicam_file();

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

  // Diagnostics: frames rendered into the fake's buffers; frames fired from input edges (FrameStart
  // on Line0..2, or LineStart once Height lines are in); edges no trigger took (no trigger On
  // with that input as its source, not acquiring, or unplugged; edges a TriggerDivider skips are
  // not counted); the last render failure (a render inside the camera's thread cannot return an
  // error: that frame goes out black).
  uint64_t frames_rendered() const;
  uint64_t line_triggers_fired() const;
  // LineStart: lines exposed (one per TriggerDivider rising edges of its source); a frame goes
  // once Height of them are in, each line rendered at its edge's time.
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
