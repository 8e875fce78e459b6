// Simulated and replay cameras (private to acquire/; built through factory.h).
//
// Both camera kinds share TriggerScheduler: a trigger (software, an in-memory GPIO edge, or the
// free-running timer) becomes a job that completes on the scheduler's thread after a latency,
// like a real camera's exposure + readout + transfer. A fault plan drops, delays or fails chosen
// triggers so that the pairing logic can be tested against late and missing buffers.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "lscal/acquire/frame_camera_device.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/line_scan_camera_device.h"
#include "lscal/acquire/settings.h"

namespace lscal::acquire::sim {

struct FaultPlan {
  std::chrono::microseconds latency{2000};   // trigger -> buffer complete
  std::chrono::microseconds late_by{300000};  // extra delay of the `late` triggers
  std::set<uint64_t> drop;  // triggers (1-based, since start) that produce nothing
  std::set<uint64_t> late;  // triggers whose buffer comes late_by later
  std::set<uint64_t> fail;  // triggers whose buffer fails (missing packets)

  // latency_ms, late_ms, drop_triggers / late_triggers / fail_triggers: "3,7,9"
  static Expected<FaultPlan> from_settings(const Settings& settings);
};

// Produces the image for a trigger (1-based sequence since start) made at `trigger_time_ns`.
using ImageProducer = std::function<Expected<cv::Mat>(uint64_t trigger_sequence, int64_t trigger_time_ns)>;
using Completion = std::function<void(Capture)>;
// Rewrites a completed capture's numbering and timestamps (replay: the recorded ones). It gets
// the capture as the scheduler made it: trigger_sequence and device_timestamp_ns = the live
// trigger's sequence and time.
using Restamp = std::function<void(Capture&)>;

class TriggerScheduler {
 public:
  TriggerScheduler(FaultPlan plan, ImageProducer produce, Completion complete);
  ~TriggerScheduler();
  void start();
  void stop();  // discards pending jobs; no completion after it returns
  // Returns the trigger sequence assigned.
  uint64_t trigger(int64_t trigger_time_ns);
  // A buffer is due by `now_ns` (or being produced) and not delivered yet.
  bool overdue(int64_t now_ns) const;

 private:
  struct Job {
    int64_t due_ns;
    uint64_t trigger_sequence;
    int64_t trigger_time_ns;
  };
  void loop();

  const FaultPlan plan_;
  const ImageProducer produce_;
  const Completion complete_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Job> jobs_;
  uint64_t triggers_ = 0;
  bool running_ = false;
  bool producing_ = false;  // a job's image is being produced and delivered
  std::thread thread_;
};

struct SimWiring {
  std::shared_ptr<InMemoryGpioChip> gpio;  // for hardware triggers
  std::string trigger_line = "trigger";    // in-memory line the cameras' Line0 input listens to
  // In-memory line a LineStart line camera counts (an encoder's wire; empty: trigger_line). A rig
  // whose static captures are triggered on trigger_line scans on another line, as a real camera's
  // encoder is wired to another input than its capture trigger.
  std::string encoder_line;
  const std::string& line_start_line() const { return encoder_line.empty() ? trigger_line : encoder_line; }
};

// Calls `tick(scheduled_ns)` every `period` on its own thread until destroyed. A tick the loaded
// host delays still carries its scheduled time, and missed ticks are made up at once: a
// free-running camera exposes on its own clock, whatever the host's scheduling.
class PeriodicTimer {
 public:
  PeriodicTimer(std::chrono::nanoseconds period, std::function<void(int64_t scheduled_ns)> tick);
  // When the next tick is due (monotonic ns).
  int64_t next_due_ns() const;
  ~PeriodicTimer();

 private:
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  int64_t next_ns_ = 0;
  std::thread thread_;
};

// Calls `on_rising` for each rising edge of an in-memory line until destroyed.
class RisingEdgeSubscription {
 public:
  RisingEdgeSubscription(std::shared_ptr<InMemoryGpioLine> line, std::function<void(int64_t)> on_rising);
  ~RisingEdgeSubscription();

 private:
  std::shared_ptr<InMemoryGpioLine> line_;
  int id_ = 0;
};

// The trigger plumbing both simulated camera kinds share: started on start(), stopped on stop().
class SimTriggerInput {
 public:
  SimTriggerInput(FaultPlan plan, SimWiring wiring) : plan_(std::move(plan)), wiring_(std::move(wiring)) {}
  // kFree: `free_period` > 0; kLine: subscribes to wiring.trigger_line; kSoftware: trigger() only.
  enum class Mode { kSoftware, kLine, kFree };
  Status start(Mode mode, std::chrono::nanoseconds free_period, ImageProducer produce, Completion complete);
  void stop();
  void software_trigger();
  // A trigger made by the camera itself at `time_ns` (LineStart: its last line's edge); returns
  // the trigger sequence assigned (0 when not started).
  uint64_t trigger_at(int64_t time_ns);
  const SimWiring& wiring() const { return wiring_; }
  Status check_wiring(Mode mode, const std::string& setting) const;
  // The cameras' do_buffer_overdue(): rendering is the simulator's cost, not camera latency.
  bool overdue() const;

 private:
  const FaultPlan plan_;
  const SimWiring wiring_;
  mutable std::mutex scheduler_mutex_;  // scheduler_ and timer_ are replaced by start/stop while overdue() reads them
  std::unique_ptr<TriggerScheduler> scheduler_;
  std::unique_ptr<RisingEdgeSubscription> edges_;
  std::unique_ptr<PeriodicTimer> timer_;
};

// The replay of a recorded scan (factory.cc, scan_replay.h) as the line camera sees it.
struct RecordedLines {
  // Refuses a configuration that does not replay the recording, naming the setting.
  std::function<Status(const LineScanConfig&)> check;
  // LineStart: when capture k (1-based) is exposed after capture 1; nullopt past the recording.
  // These times stand in for the encoder's edges (no trigger line is needed).
  std::function<std::optional<int64_t>(uint64_t capture)> capture_offset_ns;
};

// Triggers: FrameStart, one capture per trigger (software, an edge of wiring.trigger_line, the
// free-running timer at frame_rate_hz); LineStart, one line per encoder_divider rising edges of
// wiring.line_start_line() (the first edge, then every encoder_divider-th: an encoder's pulses), a
// capture after lines_per_capture lines. Each line's exposure time goes to the producer: free
// running, the capture's tick - (lines_per_capture - 1 - i) / (frame_rate_hz x lines_per_capture)
// (the tick is its last line's); LineStart, its edge's time. Either way the buffer completes (its
// host_timestamp_ns) the fault plan's latency after its last line's exposure, plus the host's delay.
class SimLineScanCamera final : public LineScanCameraDevice {
 public:
  // `produce(sequence, line_times_ns)` returns the capture for the current scene, one row per line time.
  using LineProducer = std::function<Expected<cv::Mat>(uint64_t trigger_sequence, const std::vector<int64_t>& line_times_ns)>;
  // `recorded`: a scan replay's camera (its configuration checked, LineStart paced by the recording).
  SimLineScanCamera(std::string name, FaultPlan plan, LineProducer produce, SimWiring wiring, Restamp restamp = {},
                    std::optional<RecordedLines> recorded = std::nullopt);
  ~SimLineScanCamera() override;

 protected:
  Status do_open() override { return Status::ok(); }
  Status do_configure(const LineScanConfig& config) override;
  Status do_start() override;
  Status do_stop() override;
  Status do_close() override { return Status::ok(); }
  bool do_buffer_overdue() const override { return input_.overdue(); }
  Status do_software_trigger() override;

 private:
  void line_edge(int64_t time_ns);  // LineStart
  void replay_edges();             // LineStart of a recorded scan: the pacer thread

  const LineProducer produce_;
  const Restamp restamp_;
  const std::optional<RecordedLines> recorded_;
  std::thread pacer_;                 // LineStart of a recorded scan: edges at the recorded times
  std::mutex pacer_mutex_;
  std::condition_variable pacer_wake_;
  bool pacer_stop_ = false;
  SimTriggerInput input_;
  LineScanConfig config_;
  std::unique_ptr<RisingEdgeSubscription> line_edges_;  // LineStart
  std::mutex lines_mutex_;                              // guards the LineStart state below
  uint64_t edges_ = 0;                                  // rising edges since start
  std::vector<int64_t> pending_lines_;                  // line times of the capture being exposed
  std::map<uint64_t, std::vector<int64_t>> captured_lines_;  // trigger sequence -> its line times
  uint64_t captures_ = 0;
};

class SimFrameCamera final : public FrameCameraDevice {
 public:
  using FrameProducer = std::function<Expected<cv::Mat>(uint64_t trigger_sequence)>;
  // Free running (external_trigger false): the frame exposed at this instant, asked first; nullopt:
  // produce() as triggered.
  using StreamedProducer = std::function<std::optional<Expected<cv::Mat>>(int64_t exposure_ns)>;
  SimFrameCamera(std::string name, FaultPlan plan, FrameProducer produce, SimWiring wiring, Restamp restamp = {},
                 StreamedProducer streamed = {});
  ~SimFrameCamera() override;

 protected:
  Status do_open() override { return Status::ok(); }
  Expected<FrameCameraConfig> do_configure(const FrameCameraConfig& config) override;
  Status do_start() override;
  Status do_stop() override;
  Status do_close() override { return Status::ok(); }
  bool do_buffer_overdue() const override { return input_.overdue(); }

 private:
  const FrameProducer produce_;
  const Restamp restamp_;
  const StreamedProducer streamed_;
  SimTriggerInput input_;
  FrameCameraConfig config_;
};

}  // namespace lscal::acquire::sim
