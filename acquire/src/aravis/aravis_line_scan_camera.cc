#include "aravis/aravis_line_scan_camera.h"

#include <arv.h>
#include <pthread.h>
#include <arpa/inet.h>
#include <linux/if_ether.h>
#include <sched.h>
#include <sys/socket.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "image_pool.h"

namespace lscal::acquire {

namespace {

// Takes ownership of a GError and turns it into an Error naming the feature.
Error take(GError* e, ErrorCode code, const std::string& what) {
  std::string msg = what + ": " + (e && e->message ? e->message : "unknown Aravis error");
  if (e) g_error_free(e);
  return {code, msg};
}

Status set_feature(ArvCamera* cam, const char* feature, const std::string& value, const std::string& setting) {
  GError* e = nullptr;
  arv_camera_set_string(cam, feature, value.c_str(), &e);
  if (e) {
    return take(e, ErrorCode::kUnavailable,
                "setting '" + setting + "': the camera refused " + feature + "=" + value);
  }
  // Read back: a camera may take the write and keep another value.
  const char* got = arv_camera_get_string(cam, feature, &e);
  if (e) return take(e, ErrorCode::kUnavailable, std::string("reading back ") + feature);
  if (got == nullptr || value != got)
    return Error(ErrorCode::kUnavailable, "setting '" + setting + "': the camera set " + feature + "=" + (got ? got : "?") + " instead of " + value);
  return Status::ok();
}

// True if the enumeration `feature` offers `entry`.
bool offers(ArvCamera* cam, const char* feature, const char* entry) {
  GError* e = nullptr;
  guint n = 0;
  const char** entries = arv_camera_dup_available_enumerations_as_strings(cam, feature, &n, &e);
  if (e) g_error_free(e);
  bool found = false;
  for (guint i = 0; entries != nullptr && i < n && !found; ++i) found = std::strcmp(entries[i], entry) == 0;
  g_free(entries);
  return found;
}

Status set_integer(ArvCamera* cam, const char* feature, int64_t value, const std::string& setting) {
  GError* e = nullptr;
  // Aravis does not range-check writes by default: check the GenICam bounds here.
  gint64 lo = 0, hi = 0;
  arv_camera_get_integer_bounds(cam, feature, &lo, &hi, &e);
  if (e) return take(e, ErrorCode::kUnavailable, "setting '" + setting + "': the camera has no " + feature);
  if (value < lo || value > hi) {
    return Error(ErrorCode::kInvalidArgument, "setting '" + setting + "': " + std::to_string(value) +
                                                  " is outside the camera's " + feature + " range [" +
                                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  arv_camera_set_integer(cam, feature, value, &e);
  if (e) {
    return take(e, ErrorCode::kUnavailable,
                "setting '" + setting + "': the camera refused " + feature + "=" + std::to_string(value));
  }
  // Cameras may round to their increment or clamp: a different value would break the capture geometry.
  const int64_t got = arv_camera_get_integer(cam, feature, &e);
  if (e) return take(e, ErrorCode::kUnavailable, std::string("reading back ") + feature);
  if (got != value) {
    return Error(ErrorCode::kUnavailable, "setting '" + setting + "': the camera set " + feature + "=" +
                                              std::to_string(got) + " instead of " + std::to_string(value));
  }
  return Status::ok();
}

bool has_feature(ArvCamera* cam, const char* feature) {
  GError* e = nullptr;
  const bool yes = arv_camera_is_feature_available(cam, feature, &e);
  if (e) g_error_free(e);
  return yes;
}

CaptureStatus map_status(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS: return CaptureStatus::kOk;
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID: return CaptureStatus::kMissingPackets;
    case ARV_BUFFER_STATUS_TIMEOUT: return CaptureStatus::kTimeout;
    case ARV_BUFFER_STATUS_SIZE_MISMATCH: return CaptureStatus::kSizeMismatch;
    case ARV_BUFFER_STATUS_ABORTED: return CaptureStatus::kAborted;
    default: return CaptureStatus::kFailed;
  }
}

const char* arv_status_name(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS: return "SUCCESS";
    case ARV_BUFFER_STATUS_CLEARED: return "CLEARED";
    case ARV_BUFFER_STATUS_TIMEOUT: return "TIMEOUT";
    case ARV_BUFFER_STATUS_MISSING_PACKETS: return "MISSING_PACKETS";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID: return "WRONG_PACKET_ID";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH: return "SIZE_MISMATCH";
    case ARV_BUFFER_STATUS_FILLING: return "FILLING";
    case ARV_BUFFER_STATUS_ABORTED: return "ABORTED";
    default: return "UNKNOWN";
  }
}

// GigE Vision Mono12Packed, 2 pixels in 3 bytes: B0 = P0[11:4], B1 = P1[3:0] << 4 | P0[3:0],
// B2 = P1[11:4]; each line starts on a byte (an odd width leaves half a byte pair unused).
void unpack_mono12_packed(const uint8_t* src, size_t line_bytes, cv::Mat& dst) {
  for (int r = 0; r < dst.rows; ++r) {
    const uint8_t* in = src + line_bytes * static_cast<size_t>(r);
    auto* out = dst.ptr<uint16_t>(r);
    for (int v = 0; v + 1 < dst.cols; v += 2, in += 3) {
      out[v] = static_cast<uint16_t>(in[0] << 4 | (in[1] & 0x0f));
      out[v + 1] = static_cast<uint16_t>(in[2] << 4 | in[1] >> 4);
    }
    if (dst.cols % 2 == 1) out[dst.cols - 1] = static_cast<uint16_t>(in[0] << 4 | (in[1] & 0x0f));
  }
}

// How the calling thread is scheduled, read back from the kernel: "SCHED_RR 20", "SCHED_OTHER nice -10".
std::string thread_scheduling() {
  const int policy = sched_getscheduler(0) & ~SCHED_RESET_ON_FORK;
  sched_param param{};
  sched_getparam(0, &param);
  if (policy == SCHED_RR || policy == SCHED_FIFO)
    return std::string(policy == SCHED_RR ? "SCHED_RR " : "SCHED_FIFO ") + std::to_string(param.sched_priority);
  return "SCHED_OTHER nice " + std::to_string(getpriority(PRIO_PROCESS, static_cast<id_t>(gettid())));
}

// Raises the calling thread as Aravis offers it: realtime (arv_make_thread_realtime: SCHED_RR by
// sched_setscheduler, else through rtkit); if refused, nice -10 (arv_make_thread_high_priority goes
// through rtkit only, so setpriority directly where the process may, e.g. with CAP_SYS_NICE).
// Returns what the thread got, read back (Aravis reports success for some failures).
std::string raise_thread_priority(int priority) {
  constexpr int kNice = -10;
  if (priority <= 0) return thread_scheduling();
  (void)arv_make_thread_realtime(priority);
  const int policy = sched_getscheduler(0) & ~SCHED_RESET_ON_FORK;
  if (policy == SCHED_RR || policy == SCHED_FIFO) return thread_scheduling();
  if (!arv_make_thread_high_priority(kNice)) (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), kNice);
  return thread_scheduling() + " (realtime refused)";
}

int64_t kernel_socket_buffer_limit() {
  std::ifstream in("/proc/sys/net/core/rmem_max");
  int64_t v = 0;
  return in >> v ? v : 0;
}

// Packets the kernel dropped on the UDP socket bound to local `port` because its receive buffer was
// full (/proc/net/udp, last column "drops"; this network namespace); 0 if not found.
uint64_t socket_drops(unsigned port) {
  std::ifstream in("/proc/net/udp");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string slot, local;
    if (!(fields >> slot >> local)) continue;
    const size_t colon = local.find(':');
    if (colon == std::string::npos || std::stoul(local.substr(colon + 1), nullptr, 16) != port) continue;
    std::string last, field;
    while (fields >> field) last = field;
    return last.empty() ? 0 : std::stoull(last);
  }
  return 0;
}

int info_id(ArvStream* stream, const char* name) {
  const guint n = arv_stream_get_n_infos(stream);
  for (guint i = 0; i < n; ++i) {
    const char* info = arv_stream_get_info_name(stream, i);
    if (info != nullptr && std::strcmp(info, name) == 0) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

Expected<std::unique_ptr<LineScanCameraDevice>> AravisLineScanCamera::create(const BackendSpec& spec,
                                                                             std::shared_ptr<void> companion) {
  const Settings& s = spec.settings;
  const std::string address = s.string_or("address", "");
  const std::string id = s.string_or("id", "");
  if (address.empty() == id.empty()) {
    return s.error(ErrorCode::kInvalidArgument, address.empty() ? "address" : "id",
                   "give exactly one of 'address' (IP, no discovery) or 'id' (Aravis device id)");
  }
  const std::string device = address.empty() ? id : address;
  auto watchdog = s.integer_or("watchdog_ms", 1000, 100, 60000);
  if (!watchdog) return watchdog.error();
  auto cam = std::unique_ptr<AravisLineScanCamera>(new AravisLineScanCamera(spec.role + " (aravis " + device + ")", device));
  cam->watchdog_ns_ = *watchdog * 1000000;
  cam->companion_ = std::move(companion);
  return std::unique_ptr<LineScanCameraDevice>(std::move(cam));
}

AravisLineScanCamera::AravisLineScanCamera(std::string name, std::string device)
    : LineScanCameraDevice(std::move(name)), device_(std::move(device)) {}

AravisLineScanCamera::~AravisLineScanCamera() { (void)close(); }

void AravisLineScanCamera::on_stream_event(void* self, int type, ArvBuffer* /*buffer*/) {
  // Runs on the Aravis stream thread: raise its priority there, once, and record what it got.
  if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
  auto* cam = static_cast<AravisLineScanCamera*>(self);
  std::string got = raise_thread_priority(cam->config_.stream_thread_priority);
  std::lock_guard lock(cam->transport_mutex_);
  cam->transport_.stream_thread = std::move(got);
}

Status AravisLineScanCamera::do_open() {
  GError* e = nullptr;
  camera_ = arv_camera_new(device_.c_str(), &e);
  if (!camera_) {
    return take(e, ErrorCode::kUnavailable,
                "cannot open the camera (check the address/id, the cable and that no other host controls it)");
  }
  if (!arv_camera_is_gv_device(camera_)) {
    g_clear_object(&camera_);
    return Error(ErrorCode::kInvalidArgument, "not a GigE Vision camera");
  }
  // A reopened camera (after control lost, or power-cycled) starts its frame ids again.
  have_frame_id_ = false;
  frame_id_base_ = 0;
  return Status::ok();
}

Status AravisLineScanCamera::do_configure(const LineScanConfig& c) {
  Status s = set_integer(camera_, "Width", c.width, "width");
  if (!s) return s;
  s = set_integer(camera_, "Height", c.lines_per_capture, "lines_per_capture");
  if (!s) return s;
  s = set_feature(camera_, "PixelFormat", to_string(c.pixel_format), "pixel_format");
  if (!s) return s;
  GError* e = nullptr;
  if (c.exposure_us) {
    arv_camera_set_exposure_time(camera_, *c.exposure_us, &e);
    if (e) return take(e, ErrorCode::kUnavailable, "setting 'exposure_us': the camera refused the exposure time");
  }
  if (c.gain) {
    arv_camera_set_gain(camera_, *c.gain, &e);
    if (e) return take(e, ErrorCode::kUnavailable, "setting 'gain': the camera refused the gain");
  }
  // The frame rate first: on some cameras (the fake among them) setting it resets the trigger.
  if (has_feature(camera_, "AcquisitionFrameRate")) {
    arv_camera_set_float(camera_, "AcquisitionFrameRate", c.frame_rate_hz, &e);
    if (e) return take(e, ErrorCode::kUnavailable, "setting 'frame_rate_hz': the camera refused AcquisitionFrameRate");
  }
  if (c.line_rate_hz) {
    if (!has_feature(camera_, "AcquisitionLineRate")) {
      return Error(ErrorCode::kUnavailable,
                   "setting 'line_rate_hz': the camera has no AcquisitionLineRate feature (remove the setting)");
    }
    arv_camera_set_float(camera_, "AcquisitionLineRate", *c.line_rate_hz, &e);
    if (e) return take(e, ErrorCode::kUnavailable, "setting 'line_rate_hz': the camera refused AcquisitionLineRate");
  }
  // An encoder triggers each line (LineStart), a line every encoder_divider pulses: the camera's
  // TriggerDivider (SFNC, selected by TriggerSelector) where it has one. Elsewhere the divider is
  // a vendor feature (a frequency converter, an encoder module) that this backend does not set.
  const bool divides = has_feature(camera_, "TriggerDivider");
  if (c.encoder_triggered() && c.encoder_divider != 1 && !divides)
    return Error(ErrorCode::kInvalidArgument, "setting 'encoder_divider': the camera has no TriggerDivider feature (its divider is a "
                                              "vendor feature the Aravis backend does not set): set the camera's own divider, give "
                                              "encoder_um_per_tick per divided pulse and encoder_divider 1");
  // The other trigger off first: frames of an encoder scan are not triggered (FrameStart Off: the
  // camera sends a buffer every lines_per_capture lines), and a capture after a scan must not wait
  // for encoder lines (LineStart Off, where the camera has it).
  if (c.encoder_triggered()) {
    s = set_feature(camera_, "TriggerSelector", "FrameStart", "trigger_selector");
    if (s) s = set_feature(camera_, "TriggerMode", "Off", "trigger_selector");
    if (s) s = set_feature(camera_, "TriggerSelector", "LineStart", "trigger_selector");
    if (s && divides) s = set_integer(camera_, "TriggerDivider", c.encoder_divider, "encoder_divider");
  } else {
    if (offers(camera_, "TriggerSelector", "LineStart")) {
      s = set_feature(camera_, "TriggerSelector", "LineStart", "trigger");
      if (s) s = set_feature(camera_, "TriggerMode", "Off", "trigger");
      if (!s) return s;
    }
    s = set_feature(camera_, "TriggerSelector", "FrameStart", "trigger");
  }
  if (!s) return s;
  if (c.trigger == TriggerSource::kFreeRunning) {
    s = set_feature(camera_, "TriggerMode", "Off", "trigger");
  } else {
    s = set_feature(camera_, "TriggerMode", "On", "trigger");
    if (s) s = set_feature(camera_, "TriggerSource", to_string(c.trigger), "trigger");
    if (s && c.trigger != TriggerSource::kSoftware && has_feature(camera_, "TriggerActivation"))
      s = set_feature(camera_, "TriggerActivation", "RisingEdge", "trigger");
  }
  if (!s) return s;
  if (c.packet_size > 0) {
    arv_camera_gv_set_packet_size(camera_, c.packet_size, &e);
    if (e) return take(e, ErrorCode::kUnavailable, "setting 'packet_size': the camera refused GevSCPSPacketSize");
  }
  payload_ = arv_camera_get_payload(camera_, &e);
  if (e) return take(e, ErrorCode::kUnavailable, "reading PayloadSize");
  const size_t expected = wire_bytes_per_line(c.pixel_format, c.width) * static_cast<size_t>(c.lines_per_capture);
  if (payload_ < expected) {
    return Error(ErrorCode::kUnavailable, "PayloadSize " + std::to_string(payload_) + " is smaller than " +
                                              std::to_string(c.lines_per_capture) + " lines of " +
                                              std::to_string(c.width) + " " + to_string(c.pixel_format) +
                                              " pixels = " + std::to_string(expected) + " bytes");
  }
  config_ = c;
  return Status::ok();
}

Status AravisLineScanCamera::do_start() {
  GError* e = nullptr;
  // Aravis 0.8.26 receives through an AF_PACKET ring when it may open one (arvgvstream.c, the
  // stream thread's own probe, repeated here to know which path the stream takes).
  arv_camera_gv_set_stream_options(camera_, config_.packet_socket ? ARV_GV_STREAM_OPTION_NONE
                                                                  : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  bool ring = false;
  if (config_.packet_socket) {
    const int fd = ::socket(PF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
    ring = fd >= 0;
    if (fd >= 0) ::close(fd);
  }
  stream_ = arv_camera_create_stream(camera_, reinterpret_cast<ArvStreamCallback>(&AravisLineScanCamera::on_stream_event),
                                     this, &e);
  if (!stream_) return take(e, ErrorCode::kUnavailable, "cannot create the GVSP stream");
  if (config_.socket_buffer_bytes > 0) {
    g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                 config_.socket_buffer_bytes, nullptr);
  }
  g_object_set(stream_, "packet-resend",
               config_.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER, nullptr);
  info_missing_frames_ = info_id(stream_, "n_missing_frames");
  info_missing_packets_ = info_id(stream_, "n_missing_packets");
  info_resend_requests_ = info_id(stream_, "n_resend_requests");
  info_resent_packets_ = info_id(stream_, "n_resent_packets");
  info_received_packets_ = info_id(stream_, "n_received_packets");
  have_sequence_ = false;
  underruns_explained_ = 0;
  // The UDP socket's drops mean something only when the driver reads it.
  stream_port_ = !ring && ARV_IS_GV_STREAM(stream_) ? arv_gv_stream_get_port(ARV_GV_STREAM(stream_)) : 0;
  socket_drops_explained_ = stream_port_ != 0 ? socket_drops(stream_port_) : 0;
  socket_drops_at_start_ = socket_drops_explained_;
  {
    std::lock_guard lock(transport_mutex_);
    const std::string stream_thread = transport_.stream_thread;  // the INIT callback may have run already
    transport_ = {};
    transport_.stream_thread = stream_thread;
    transport_.socket_buffer_requested = config_.socket_buffer_bytes;
    transport_.receive_path = ring ? "AF_PACKET ring" : "UDP socket";
    transport_.socket_buffer_limit = kernel_socket_buffer_limit();
  }
  for (int i = 0; i < config_.buffer_count; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload_, nullptr));
  // As many capture images as stream buffers: enough while the consumer keeps up.
  images_ = std::make_unique<ImagePool>(config_.lines_per_capture, config_.width,
                                        bytes_per_pixel(config_.pixel_format) == 1 ? CV_8UC1 : CV_16UC1,
                                        static_cast<size_t>(config_.buffer_count));
  receiving_ = true;
  receiver_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "lscal-arv-rx");
    receive_loop();
  });
  arv_camera_start_acquisition(camera_, &e);
  if (e) {
    receiving_ = false;
    receiver_.join();
    g_clear_object(&stream_);
    return take(e, ErrorCode::kUnavailable, "AcquisitionStart failed");
  }
  return Status::ok();
}

Status AravisLineScanCamera::do_stop() {
  GError* e = nullptr;
  // A camera that is gone cannot acknowledge AcquisitionStop (Aravis would retry for seconds).
  if (camera_ && !control_lost()) arv_camera_stop_acquisition(camera_, &e);
  receiving_ = false;
  if (receiver_.joinable()) receiver_.join();
  if (stream_port_ != 0) {
    const uint64_t drops = socket_drops(stream_port_);
    std::lock_guard lock(transport_mutex_);
    transport_.socket_drops = drops - socket_drops_at_start_;
  }
  // Unreferencing the stream stops its thread and frees the pool.
  g_clear_object(&stream_);
  if (e) return take(e, ErrorCode::kUnavailable, "AcquisitionStop failed");
  return Status::ok();
}

Status AravisLineScanCamera::do_close() {
  g_clear_object(&camera_);
  return Status::ok();
}

Status AravisLineScanCamera::do_software_trigger() {
  GError* e = nullptr;
  arv_camera_software_trigger(camera_, &e);
  if (e) return take(e, ErrorCode::kUnavailable, "TriggerSoftware failed");
  return Status::ok();
}

TransportStats AravisLineScanCamera::do_transport_stats() const {
  std::lock_guard lock(transport_mutex_);
  return transport_;
}

void AravisLineScanCamera::update_transport_stats() {
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
  auto info = [&](int id) -> uint64_t { return id >= 0 ? arv_stream_get_info_uint64(stream_, static_cast<guint>(id)) : 0; };
  const uint64_t missing_frames = info(info_missing_frames_), missing_packets = info(info_missing_packets_),
                 resend_requests = info(info_resend_requests_), resent = info(info_resent_packets_),
                 received = info(info_received_packets_);
  std::lock_guard lock(transport_mutex_);
  transport_.completed_buffers = completed;
  transport_.failures = failures;
  transport_.underruns = underruns;
  transport_.missing_frames = missing_frames;
  transport_.missing_packets = missing_packets;
  transport_.resend_requests = resend_requests;
  transport_.resent_packets = resent;
  transport_.received_packets = received;
}

uint64_t AravisLineScanCamera::unwrap_frame_id(uint64_t id, bool failed) {
  // A failed buffer whose leader packet was lost keeps the frame id of its previous use (0 for a
  // buffer never filled, an id GigE Vision never sends): it is the frame after the last one seen
  // (Aravis completes frames in order).
  if (failed && have_frame_id_) {
    const uint64_t step = (id - last_frame_id_) & 0xffff;
    const bool ahead = id != 0 && ((id > 0xffff || last_frame_id_ > 0xffff) ? id > last_frame_id_ : step != 0 && step < 0x8000);
    if (!ahead) id = last_frame_id_ == 0xffff ? 1 : last_frame_id_ + 1;
  }
  // GigE Vision 1.x block ids are 16 bit and skip 0 (65535 is followed by 1): count the wraps so
  // that sequences keep growing by one per frame.
  if (have_frame_id_ && id < last_frame_id_ && last_frame_id_ - id > 0x8000 && last_frame_id_ <= 0xffff)
    frame_id_base_ += 0xffff;
  have_frame_id_ = true;
  last_frame_id_ = id;
  return frame_id_base_ + id;
}

Capture AravisLineScanCamera::to_capture(ArvBuffer* buffer) {
  Capture c;
  c.host_timestamp_ns = monotonic_now_ns();
  c.device_timestamp_ns = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  c.sequence = unwrap_frame_id(arv_buffer_get_frame_id(buffer), status != ARV_BUFFER_STATUS_SUCCESS);
  c.status = map_status(status);
  if (!c.ok()) {
    c.detail = std::string("Aravis buffer status ") + arv_status_name(status);
    return c;
  }
  size_t size = 0;
  const void* data = arv_buffer_get_image_data(buffer, &size);
  const int w = arv_buffer_get_image_width(buffer);
  const int h = arv_buffer_get_image_height(buffer);
  const size_t line_bytes = wire_bytes_per_line(config_.pixel_format, config_.width);
  const size_t expected = line_bytes * static_cast<size_t>(config_.lines_per_capture);
  if (data == nullptr || w != config_.width || h != config_.lines_per_capture || size < expected) {
    c.status = CaptureStatus::kSizeMismatch;
    c.detail = "received " + std::to_string(w) + "x" + std::to_string(h) + " (" + std::to_string(size) +
               " bytes), configured " + std::to_string(config_.width) + "x" + std::to_string(config_.lines_per_capture);
    return c;
  }
  c.image = images_->take();
  if (config_.pixel_format == LinePixelFormat::kMono12Packed) {
    unpack_mono12_packed(static_cast<const uint8_t*>(data), line_bytes, c.image);
  } else {
    std::memcpy(c.image.data, data, expected);
  }
  return c;
}

void AravisLineScanCamera::receive_loop() {
  // When no buffer has come for watchdog_ms, read the control channel privilege (GVCP, unicast)
  // as Aravis's heartbeat does, and report at once a camera that does not answer or no longer
  // grants us control (power-cycled, reset, or our heartbeat timed out on its side). Aravis's
  // own "control-lost" signal is not used: it needs 6-14 s, and GLib holds a reference to the
  // device while a handler runs on the heartbeat thread, so a close() during that emission left
  // the last reference there and the device's finalize joined its own thread (GLib aborts with
  // "Resource deadlock avoided"; seen in CI when a replugged camera was reopened at once).
  constexpr guint64 kControlChannelPrivilegeRegister = 0x0a00;  // GigE Vision bootstrap register
  constexpr guint32 kControlOrExclusive = (1u << 1) | (1u << 0);
  // One below the stream thread: it copies buffers out so that Aravis never runs out of them.
  const int own_priority = config_.stream_thread_priority > 0 ? std::max(1, config_.stream_thread_priority - 1) : 0;
  const std::string scheduling = raise_thread_priority(own_priority);
  {
    std::lock_guard lock(transport_mutex_);
    transport_.receive_thread = scheduling;
  }
  int64_t last_activity = monotonic_now_ns();
  while (receiving_) {
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream_, 100000);  // us; re-checks receiving_
    if (buffer == nullptr) {
      if (monotonic_now_ns() - last_activity < watchdog_ns_ || control_lost()) continue;
      guint32 value = 0;
      GError* e = nullptr;
      if (!arv_device_read_register(arv_camera_get_device(camera_), kControlChannelPrivilegeRegister, &value, &e)) {
        report_control_lost(take(e, ErrorCode::kUnavailable, "the camera does not answer register reads"));
      } else {
        if (e) g_error_free(e);
        if ((value & kControlOrExclusive) == 0)
          report_control_lost(Error(ErrorCode::kUnavailable,
                                    "the camera no longer grants this host control (it was power-cycled or reset, "
                                    "or our heartbeat timed out on its side); close and open it again"));
      }
      last_activity = monotonic_now_ns();
      continue;
    }
    last_activity = monotonic_now_ns();
    Capture c = to_capture(buffer);
    arv_stream_push_buffer(stream_, buffer);
    // A gap in the frame ids: Aravis had no free buffer for those frames (an underrun: this
    // thread fell behind), or none of their packets arrived. The underruns are counted when the
    // frames arrive, while buffers from before the gap may still wait in the stream's output
    // queue: underruns not yet explained by a gap or a failed buffer explain the next one.
    update_transport_stats();
    const uint64_t underruns = do_transport_stats().underruns;
    // Counters cannot apportion a burst exactly: an underrun or a kernel drop since the previous
    // gap explains this one (a failed buffer of the same burst is credited to it as well). Else no
    // packet of the frames arrived at the socket: lost on the wire, or not sent.
    const bool gap = have_sequence_ && c.sequence > last_sequence_ + 1;
    if (gap) {
      const uint64_t drops = stream_port_ != 0 ? socket_drops(stream_port_) : 0;
      if (underruns > underruns_explained_) c.gap_cause = "buffer underrun (Aravis had no free buffer)";
      else if (drops > socket_drops_explained_) c.gap_cause = "socket buffer overflow (the kernel dropped packets)";
      else c.gap_cause = "frame-id gap";
      underruns_explained_ = underruns;
      socket_drops_explained_ = drops;
      std::lock_guard lock(transport_mutex_);
      transport_.socket_drops = drops - socket_drops_at_start_;
    }
    if (!have_sequence_ || c.sequence > last_sequence_) last_sequence_ = c.sequence;
    have_sequence_ = true;
    deliver(std::move(c));
  }
}

}  // namespace lscal::acquire
