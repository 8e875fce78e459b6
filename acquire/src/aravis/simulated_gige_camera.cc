#include "lscal/acquire/simulated_gige_camera.h"

#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <algorithm>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scene_renderer.h"

#ifdef LSCAL_WITH_ARAVIS
#include <arv.h>
#include <opencv2/core.hpp>
#endif

namespace lscal::acquire {

Status SimulatedGigeCameraOptions::check() const {
  if (address.rfind("127.", 0) != 0) {
    return Error(ErrorCode::kInvalidArgument, "simulated GigE camera: address '" + address +
                                                  "' is not a loopback address (use 127.0.0.1)");
  }
  if (serial.empty()) return Error(ErrorCode::kInvalidArgument, "simulated GigE camera: empty serial");
  if (trigger_line.empty() || encoder_line.empty() || trigger_line == encoder_line)
    return Error(ErrorCode::kInvalidArgument,
                 "simulated GigE camera: trigger_line '" + trigger_line + "' (Line0) and encoder_line '" + encoder_line +
                     "' (Line1) must be two different in-memory lines (e.g. trigger_line: trigger, encoder_line: encoder)");
  return Status::ok();
}

// As lscald finds its web page (config.cc, default_web_assets): installed, else the source tree.
Expected<std::string> simulated_gige_genicam_file() {
  constexpr const char* kName = "/lscal-fake-line-scan.xml";
  std::vector<std::string> candidates;
#ifdef LSCAL_GENICAM_DIR
  candidates.push_back(std::string(LSCAL_GENICAM_DIR) + kName);
#endif
#ifdef LSCAL_SOURCE_GENICAM_DIR
  candidates.push_back(std::string(LSCAL_SOURCE_GENICAM_DIR) + kName);
#endif
  std::string tried;
  for (const std::string& path : candidates) {
    if (::access(path.c_str(), R_OK) == 0) return path;
    tried += (tried.empty() ? "" : ", ") + path;
  }
  return Error(ErrorCode::kNotFound, "simulated GigE camera: its GenICam file is not readable (tried " + tried +
                                         "): install lscal, or give genicam_file");
}

Status check_private_loopback_network(const std::string& who) {
  const std::string how =
      " (run it in a private network namespace: unshare -n sh -c 'ip link set lo up; exec <command>')";
  struct if_nameindex* names = if_nameindex();
  if (names == nullptr) return Error(ErrorCode::kUnavailable, who + ": cannot list the network interfaces" + how);
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  std::string others;
  bool loopback_up = false;
  for (struct if_nameindex* n = names; n->if_index != 0 && n->if_name != nullptr; ++n) {
    struct ifreq req {};
    std::strncpy(req.ifr_name, n->if_name, IFNAMSIZ - 1);
    const bool known = fd >= 0 && ioctl(fd, SIOCGIFFLAGS, &req) == 0;
    if (known && (req.ifr_flags & IFF_LOOPBACK) != 0) {
      loopback_up = loopback_up || (req.ifr_flags & IFF_UP) != 0;
    } else {
      others += (others.empty() ? "" : ", ") + std::string(n->if_name);
    }
  }
  if (fd >= 0) ::close(fd);
  if_freenameindex(names);
  if (!others.empty()) {
    return Error(ErrorCode::kUnavailable,
                 who + ": refusing to start the fake GigE Vision camera: this network namespace has interfaces "
                       "other than loopback (" + others + "), and the fake answers discovery broadcasts" + how);
  }
  if (!loopback_up) return Error(ErrorCode::kUnavailable, who + ": the loopback interface is down" + how);
  return Status::ok();
}

#ifdef LSCAL_WITH_ARAVIS

namespace {
// The trigger registers of acquire/genicam/lscal-fake-line-scan.xml (its header explains them).
// TriggerMode: one bit per trigger in the fake's own mode register, whose engine then free-runs
// (0), takes software triggers (1, FrameStart On) or sends nothing by itself (2, LineStart On).
constexpr guint32 kModeRegister = ARV_FAKE_CAMERA_REGISTER_TRIGGER_MODE;
constexpr guint32 kFrameStartOn = 1, kLineStartOn = 2;
// Each trigger's settings at 0x20 x its TriggerSelector value; FrameStart's source is the engine's.
constexpr guint32 kFrameStart = 0, kLineStart = 2, kSelectorStride = 0x20;
constexpr guint32 kSourceRegister = ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOURCE, kDividerRegister = 0x314;
constexpr guint32 kSoftware = 1;                           // TriggerSource value
constexpr guint32 kLine0 = 0, kLine1 = 2;                  // TriggerSource values of the wired inputs
guint32 source_register(guint32 selector) { return kSourceRegister + kSelectorStride * selector; }
guint32 divider_register(guint32 selector) { return kDividerRegister + kSelectorStride * selector; }
}  // namespace

struct SimulatedGigeCamera::Impl {
  SimulatedGigeCameraOptions options;
  std::string genicam;  // the file the fake serves
  std::shared_ptr<SceneRenderer> renderer;
  std::shared_ptr<SimulatedOperator> scene_operator;
  struct Input {
    std::shared_ptr<InMemoryGpioLine> line;
    int listener_id = 0;
  };
  std::vector<Input> inputs;

  // Guards `fake`: unplug/replug against the input worker. The fill callback runs on the fake's
  // own thread and must not take it (the worker holds it while waiting for that thread).
  mutable std::mutex mutex;
  ArvGvFakeCamera* fake = nullptr;

  std::atomic<uint64_t> rendered{0}, fired{0}, ignored{0};
  mutable std::mutex error_mutex;
  std::optional<Error> render_error;

  // Input edges (the TriggerSource value of their input, their time) are handed from the GPIO
  // listeners (the trigger output's and the belt's threads) to a worker, in the order they came.
  struct Edge {
    guint32 input;
    int64_t time_ns;
  };
  std::mutex edge_mutex;
  std::condition_variable edge_wake;
  std::deque<Edge> pending_edges;
  bool stopping = false;
  std::thread worker;

  // Worker thread only: the trigger armed at the last edge (mode bits, selector, source; a change,
  // or acquisition stopped, starts afresh), its source's rising edges counted for TriggerDivider,
  // and LineStart's lines of the buffer being exposed.
  struct Armed {
    guint32 mode = 0, selector = 0, source = 0;
    bool operator==(const Armed&) const = default;
  };
  std::optional<Armed> armed;
  uint64_t source_edges = 0;
  std::vector<int64_t> exposing_lines;
  // The line times of the LineStart buffers triggered and not yet filled, in order, for the fill
  // callback (the fake fills after acknowledging the trigger: the next may be queued).
  std::mutex line_times_mutex;
  std::deque<std::vector<int64_t>> sending_line_times;
  std::atomic<uint64_t> lines_exposed{0};

  Status plug() {
    std::lock_guard lock(mutex);
    if (fake != nullptr) return Status::ok();
    Status net = check_private_loopback_network("simulated GigE camera " + options.address);
    if (!net) return net;
    fake = arv_gv_fake_camera_new_full(options.address.c_str(), options.serial.c_str(), genicam.c_str());
    if (fake == nullptr || !arv_gv_fake_camera_is_running(fake)) {
      g_clear_object(&fake);
      return Error(ErrorCode::kUnavailable, "simulated GigE camera " + options.address +
                                                ": Aravis's fake camera did not start (is the address on an interface that is "
                                                "up, is port 3956 free, is the GenICam file '" + genicam + "' readable?)");
    }
    ArvFakeCamera* regs = arv_gv_fake_camera_get_fake_camera(fake);
    arv_fake_camera_set_fill_pattern(regs, &Impl::fill, this);
    // In trigger mode the fake checks its trigger register once per 1/trigger_frequency; the
    // default 25 Hz would add up to 40 ms to every trigger.
    arv_fake_camera_set_trigger_frequency(regs, 1000.0);
    // Power-up values the fake's plain memory cannot hold by itself (it starts at 0).
    for (guint32 selector : {kFrameStart, kLineStart}) arv_fake_camera_write_register(regs, divider_register(selector), 1);
    return Status::ok();
  }

  void unplug_locked() { g_clear_object(&fake); }  // joins the fake's thread, closes its sockets

  static void fill(ArvBuffer* buffer, void* self, guint32 /*exposure_us*/, guint32 /*gain*/, ArvPixelFormat format) {
    static_cast<Impl*>(self)->render_into(buffer, format);
  }

  void render_into(ArvBuffer* buffer, ArvPixelFormat format) {
    // arv_buffer_get_data() reports size 0 inside the fill callback: bound writes by the geometry.
    const int w = arv_buffer_get_image_width(buffer);
    const int h = arv_buffer_get_image_height(buffer);
    auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
    const int bits = ARV_PIXEL_FORMAT_BIT_PER_PIXEL(format);
    const bool packed = format == ARV_PIXEL_FORMAT_MONO_12_PACKED;
    if (data == nullptr || w <= 0 || h <= 0 || (bits != 8 && bits != 16 && !packed)) {
      set_error(Error(ErrorCode::kInvalidArgument, "simulated GigE camera: cannot render pixel format " +
                                                       std::to_string(format) + " (" + std::to_string(bits) +
                                                       " bits per pixel); use Mono8, Mono12, Mono12Packed or Mono16"));
      return;
    }
    const int depth = bits == 8 ? CV_8U : CV_16U;
    cv::Mat unpacked;
    cv::Mat out = packed ? (unpacked = cv::Mat(h, w, CV_16UC1)) : cv::Mat(h, w, CV_MAKETYPE(depth, 1), data);
    out.setTo(0);
    // A moving target (a conveyor: SceneRenderer::moving_lines) first, in the order the fake sends
    // its frames; else the pose the operator holds.
    std::optional<std::vector<int64_t>> times;
    {
      std::lock_guard lock(line_times_mutex);
      if (!sending_line_times.empty()) times = std::move(sending_line_times.front()), sending_line_times.pop_front();
    }
    // LineStart: each line at its encoder edge's time (SceneRenderer::lines_at).
    std::optional<Expected<cv::Mat>> at = times && static_cast<int>(times->size()) == h ? renderer->lines_at(*times) : std::nullopt;
    auto moving = at ? std::move(at) : renderer->moving_lines(rendered + 1, h);
    auto img = moving ? std::move(*moving) : renderer->render_line(scene_operator->pose(), h);
    if (!img) {
      set_error(img.error().with_context("simulated GigE camera"));
      return;
    }
    if (img->channels() != 1 || img->rows != h) {
      set_error(Error(ErrorCode::kInternal, "simulated GigE camera: the renderer gave " + std::to_string(img->rows) +
                                                " rows x " + std::to_string(img->channels()) + " channels for " +
                                                std::to_string(h) + " lines"));
      return;
    }
    // Columns beyond the rendered sensor stay black; an 8-bit render into Mono16 keeps its values,
    // a 16-bit render into Mono8 keeps its high byte.
    const int cols = std::min(w, img->cols);
    const double scale = img->depth() == depth ? 1.0 : (depth == CV_8U ? 1.0 / 256.0 : 1.0);
    cv::Mat roi = out(cv::Rect(0, 0, cols, h));
    (*img)(cv::Rect(0, 0, cols, h)).convertTo(roi, depth, scale);
    if (packed) pack_mono12(unpacked, data);
    ++rendered;
  }

  // GigE Vision Mono12Packed (the inverse of the backend's unpacking): B0 = P0[11:4],
  // B1 = P1[3:0] << 4 | P0[3:0], B2 = P1[11:4]; values above 4095 are clipped.
  static void pack_mono12(const cv::Mat& src, uint8_t* dst) {
    const size_t line_bytes = (static_cast<size_t>(src.cols) * 3 + 1) / 2;
    for (int r = 0; r < src.rows; ++r) {
      const auto* in = src.ptr<uint16_t>(r);
      uint8_t* o = dst + line_bytes * static_cast<size_t>(r);
      for (int v = 0; v < src.cols; v += 2, o += 3) {
        const unsigned p0 = std::min<unsigned>(in[v], 4095);
        const unsigned p1 = v + 1 < src.cols ? std::min<unsigned>(in[v + 1], 4095) : 0;
        o[0] = static_cast<uint8_t>(p0 >> 4);
        o[1] = static_cast<uint8_t>((p1 & 0x0f) << 4 | (p0 & 0x0f));
        if (v + 1 < src.cols) o[2] = static_cast<uint8_t>(p1 >> 4);
      }
    }
  }

  void set_error(Error e) {
    std::lock_guard lock(error_mutex);
    render_error = std::move(e);
  }

  void on_edge(guint32 input, int64_t time_ns) {
    {
      std::lock_guard lock(edge_mutex);
      pending_edges.push_back({input, time_ns});
    }
    edge_wake.notify_one();
  }

  void edge_loop() {
    std::unique_lock edge_lock(edge_mutex);
    while (true) {
      edge_wake.wait(edge_lock, [this] { return stopping || !pending_edges.empty(); });
      if (stopping) return;
      const Edge edge = pending_edges.front();
      pending_edges.pop_front();
      edge_lock.unlock();
      take_edge(edge.input, edge.time_ns);
      edge_lock.lock();
    }
  }

  // The electrical inputs the fake lacks. A rising edge on `input` goes to the trigger that is On
  // with it as TriggerSource, while acquiring: LineStart (if On) or FrameStart, the first edge and
  // then every TriggerDivider-th. FrameStart: that edge sends one frame. LineStart: it is one line,
  // and the frame goes once Height lines are in, its lines rendered at their edges' times.
  void take_edge(guint32 input, int64_t time_ns) {
    std::lock_guard lock(mutex);
    ArvFakeCamera* regs = fake != nullptr ? arv_gv_fake_camera_get_fake_camera(fake) : nullptr;
    Armed now;
    if (regs == nullptr || arv_fake_camera_get_acquisition_status(regs) == 0 ||
        !arv_fake_camera_read_register(regs, kModeRegister, &now.mode) || (now.mode & (kFrameStartOn | kLineStartOn)) == 0) {
      armed.reset();  // a stopped or free-running camera starts its next buffer afresh
      ++ignored;
      return;
    }
    now.selector = (now.mode & kLineStartOn) != 0 ? kLineStart : kFrameStart;
    (void)arv_fake_camera_read_register(regs, source_register(now.selector), &now.source);
    if (armed != now) {
      armed = now;
      source_edges = 0;
      exposing_lines.clear();
    }
    if (input != now.source) {
      ++ignored;
      return;
    }
    guint32 divider = 1;
    (void)arv_fake_camera_read_register(regs, divider_register(now.selector), &divider);
    if (source_edges++ % std::max<guint32>(divider, 1) != 0) return;
    const bool line_start = now.selector == kLineStart;
    if (line_start) {
      guint32 height = 0;
      (void)arv_fake_camera_read_register(regs, ARV_FAKE_CAMERA_REGISTER_HEIGHT, &height);
      exposing_lines.push_back(time_ns);
      ++lines_exposed;
      if (exposing_lines.size() < std::max<guint32>(height, 1)) return;
      std::lock_guard times_lock(line_times_mutex);
      sending_line_times.push_back(std::move(exposing_lines));
      exposing_lines.clear();
    }
    if (send_frame(regs, now)) {
      ++fired;
    } else {
      ++ignored;  // the fake did not take it (acquisition stopped meanwhile)
      if (line_start) {
        std::lock_guard times_lock(line_times_mutex);
        if (!sending_line_times.empty()) sending_line_times.pop_back();
      }
    }
  }

  // One frame through the fake's software trigger: its engine set to FrameStart On with source
  // Software for that frame, then back to what the host set (the host writes neither while
  // streaming). The mode goes last: the engine fires only once all three are set.
  bool send_frame(ArvFakeCamera* regs, const Armed& host) {
    guint32 engine_source = kSoftware;
    (void)arv_fake_camera_read_register(regs, kSourceRegister, &engine_source);
    arv_fake_camera_write_register(regs, kSourceRegister, kSoftware);
    arv_fake_camera_write_register(regs, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 1);
    if (host.mode != kFrameStartOn) arv_fake_camera_write_register(regs, kModeRegister, kFrameStartOn);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    guint32 pending = 1;
    while (arv_fake_camera_read_register(regs, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, &pending) && pending != 0 &&
           arv_fake_camera_get_acquisition_status(regs) != 0 && std::chrono::steady_clock::now() < deadline && !stopping_now())
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    if (host.mode != kFrameStartOn) arv_fake_camera_write_register(regs, kModeRegister, host.mode);
    arv_fake_camera_write_register(regs, kSourceRegister, engine_source);
    if (pending == 0) return true;
    arv_fake_camera_write_register(regs, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 0);
    return false;
  }

  bool stopping_now() {
    std::lock_guard lock(edge_mutex);
    return stopping;
  }
};

Expected<std::shared_ptr<SimulatedGigeCamera>> SimulatedGigeCamera::start(const SimulatedGigeCameraOptions& options,
                                                                          std::shared_ptr<SceneRenderer> renderer,
                                                                          std::shared_ptr<SimulatedOperator> scene_operator,
                                                                          std::shared_ptr<InMemoryGpioChip> gpio) {
  if (Status s = options.check(); !s) return s.error();
  if (!renderer || !scene_operator) {
    return Error(ErrorCode::kInvalidArgument,
                 "simulated GigE camera: needs a renderer and a simulated operator (BackendContext)");
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  if (options.genicam_file.empty()) {
    auto ours = simulated_gige_genicam_file();
    if (!ours) return ours.error();
    impl->genicam = *ours;
  } else {
    impl->genicam = options.genicam_file;
  }
  impl->renderer = std::move(renderer);
  impl->scene_operator = std::move(scene_operator);
  if (Status s = impl->plug(); !s) return s.error();
  Impl* raw = impl.get();
  impl->worker = std::thread([raw] { raw->edge_loop(); });
  if (gpio) {
    for (auto [name, input] : {std::pair{options.trigger_line, kLine0}, std::pair{options.encoder_line, kLine1}}) {
      Impl::Input in{gpio->line(name), 0};
      in.listener_id = in.line->add_listener([raw, input = input](const GpioEdge& e) {
        if (e.level) raw->on_edge(input, e.timestamp_ns);
      });
      impl->inputs.push_back(std::move(in));
    }
  }
  return std::shared_ptr<SimulatedGigeCamera>(new SimulatedGigeCamera(std::move(impl)));
}

SimulatedGigeCamera::SimulatedGigeCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

SimulatedGigeCamera::~SimulatedGigeCamera() {
  for (const Impl::Input& in : impl_->inputs) in.line->remove_listener(in.listener_id);
  {
    std::lock_guard lock(impl_->edge_mutex);
    impl_->stopping = true;
  }
  impl_->edge_wake.notify_all();
  impl_->worker.join();
  std::lock_guard lock(impl_->mutex);
  impl_->unplug_locked();
}

const SimulatedGigeCameraOptions& SimulatedGigeCamera::options() const { return impl_->options; }

Status SimulatedGigeCamera::unplug() {
  std::lock_guard lock(impl_->mutex);
  impl_->unplug_locked();
  return Status::ok();
}

Status SimulatedGigeCamera::replug() { return impl_->plug(); }

bool SimulatedGigeCamera::plugged() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->fake != nullptr;
}

uint64_t SimulatedGigeCamera::frames_rendered() const { return impl_->rendered; }
uint64_t SimulatedGigeCamera::line_triggers_fired() const { return impl_->fired; }
uint64_t SimulatedGigeCamera::lines_exposed() const { return impl_->lines_exposed; }

std::optional<uint32_t> SimulatedGigeCamera::read_register(uint32_t address) const {
  std::lock_guard lock(impl_->mutex);
  guint32 value = 0;
  if (impl_->fake == nullptr || !arv_fake_camera_read_register(arv_gv_fake_camera_get_fake_camera(impl_->fake), address, &value))
    return std::nullopt;
  return value;
}
uint64_t SimulatedGigeCamera::line_triggers_ignored() const { return impl_->ignored; }

std::optional<Error> SimulatedGigeCamera::last_render_error() const {
  std::lock_guard lock(impl_->error_mutex);
  return impl_->render_error;
}

#else  // !LSCAL_WITH_ARAVIS

struct SimulatedGigeCamera::Impl {
  SimulatedGigeCameraOptions options;
};

Expected<std::shared_ptr<SimulatedGigeCamera>> SimulatedGigeCamera::start(const SimulatedGigeCameraOptions&,
                                                                          std::shared_ptr<SceneRenderer>,
                                                                          std::shared_ptr<SimulatedOperator>,
                                                                          std::shared_ptr<InMemoryGpioChip>) {
  return Error(ErrorCode::kUnavailable,
               "simulated GigE camera: this build has no Aravis backend (reconfigure with -DLSCAL_WITH_ARAVIS=ON)");
}
SimulatedGigeCamera::SimulatedGigeCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimulatedGigeCamera::~SimulatedGigeCamera() = default;
const SimulatedGigeCameraOptions& SimulatedGigeCamera::options() const { return impl_->options; }
Status SimulatedGigeCamera::unplug() { return Status::ok(); }
Status SimulatedGigeCamera::replug() { return start({}, nullptr, nullptr, nullptr).error(); }
bool SimulatedGigeCamera::plugged() const { return false; }
uint64_t SimulatedGigeCamera::frames_rendered() const { return 0; }
uint64_t SimulatedGigeCamera::line_triggers_fired() const { return 0; }
uint64_t SimulatedGigeCamera::lines_exposed() const { return 0; }
std::optional<uint32_t> SimulatedGigeCamera::read_register(uint32_t) const { return std::nullopt; }
uint64_t SimulatedGigeCamera::line_triggers_ignored() const { return 0; }
std::optional<Error> SimulatedGigeCamera::last_render_error() const { return std::nullopt; }

#endif

}  // namespace lscal::acquire
