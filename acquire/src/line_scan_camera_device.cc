#include "lscal/acquire/line_scan_camera_device.h"

#include <limits>

namespace lscal::acquire {

const char* to_string(LinePixelFormat format) {
  switch (format) {
    case LinePixelFormat::kMono8: return "Mono8";
    case LinePixelFormat::kMono12: return "Mono12";
    case LinePixelFormat::kMono12Packed: return "Mono12Packed";
    case LinePixelFormat::kMono16: return "Mono16";
  }
  return "?";
}

Expected<LinePixelFormat> parse_line_pixel_format(const std::string& text) {
  if (text == "Mono8") return LinePixelFormat::kMono8;
  if (text == "Mono12") return LinePixelFormat::kMono12;
  if (text == "Mono12Packed") return LinePixelFormat::kMono12Packed;
  if (text == "Mono16") return LinePixelFormat::kMono16;
  return Error(ErrorCode::kInvalidArgument,
               "unknown pixel format '" + text + "' (use Mono8, Mono12, Mono12Packed or Mono16)");
}

int bytes_per_pixel(LinePixelFormat format) { return format == LinePixelFormat::kMono8 ? 1 : 2; }

size_t wire_bytes_per_line(LinePixelFormat format, int width) {
  const size_t w = static_cast<size_t>(width);
  return format == LinePixelFormat::kMono12Packed ? (w * 3 + 1) / 2 : w * static_cast<size_t>(bytes_per_pixel(format));
}

const char* to_string(TriggerSource source) {
  switch (source) {
    case TriggerSource::kFreeRunning: return "FreeRunning";
    case TriggerSource::kSoftware: return "Software";
    case TriggerSource::kLine0: return "Line0";
    case TriggerSource::kLine1: return "Line1";
    case TriggerSource::kLine2: return "Line2";
  }
  return "?";
}

Expected<TriggerSource> parse_trigger_source(const std::string& text) {
  for (TriggerSource s : {TriggerSource::kFreeRunning, TriggerSource::kSoftware, TriggerSource::kLine0,
                          TriggerSource::kLine1, TriggerSource::kLine2}) {
    if (text == to_string(s)) return s;
  }
  return Error(ErrorCode::kInvalidArgument,
               "unknown trigger source '" + text + "' (use FreeRunning, Software, Line0, Line1 or Line2)");
}

Status LineScanConfig::check() const {
  auto bad = [](const std::string& key, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, "setting '" + key + "': " + why));
  };
  if (width < 1 || width > 65535) return bad("width", std::to_string(width) + " is outside [1, 65535]");
  if (lines_per_capture < 1 || lines_per_capture > 65535)
    return bad("lines_per_capture", std::to_string(lines_per_capture) + " is outside [1, 65535]");
  if (exposure_us && !(*exposure_us > 0.0)) return bad("exposure_us", "must be > 0");
  if (gain && !(*gain >= 0.0)) return bad("gain", "must be >= 0");
  if (line_rate_hz && !(*line_rate_hz > 0.0)) return bad("line_rate_hz", "must be > 0");
  if (!(frame_rate_hz > 0.0)) return bad("frame_rate_hz", "must be > 0");
  if (packet_size != 0 && (packet_size < 576 || packet_size > 16384))
    return bad("packet_size", std::to_string(packet_size) + " is outside [576, 16384] (0 = camera default)");
  if (socket_buffer_bytes < 0) return bad("socket_buffer_bytes", "must be >= 0");
  if (stream_thread_priority < 0 || stream_thread_priority > 99)
    return bad("stream_thread_priority", "must be in [0, 99]");
  if (buffer_count < 2 || buffer_count > 1024) return bad("buffer_count", "must be in [2, 1024]");
  return Status::ok();
}

Expected<LineScanConfig> LineScanConfig::from_settings(const Settings& s) {
  LineScanConfig c;
  auto width = s.integer_or("width", c.width, 1, 65535);
  if (!width) return width.error();
  c.width = static_cast<int>(*width);
  auto lines = s.integer_or("lines_per_capture", c.lines_per_capture, 1, 65535);
  if (!lines) return lines.error();
  c.lines_per_capture = static_cast<int>(*lines);
  if (s.has("pixel_format")) {
    auto f = parse_line_pixel_format(s.string_or("pixel_format", ""));
    if (!f) return s.error(ErrorCode::kInvalidArgument, "pixel_format", f.error().message);
    c.pixel_format = *f;
  }
  if (s.has("trigger")) {
    auto t = parse_trigger_source(s.string_or("trigger", ""));
    if (!t) return s.error(ErrorCode::kInvalidArgument, "trigger", t.error().message);
    c.trigger = *t;
  }
  const double inf = std::numeric_limits<double>::max();
  for (auto [key, field] : {std::pair{"exposure_us", &c.exposure_us}, std::pair{"gain", &c.gain},
                            std::pair{"line_rate_hz", &c.line_rate_hz}}) {
    if (!s.has(key)) continue;
    auto v = s.number_or(key, 0.0, 0.0, inf);
    if (!v) return v.error();
    *field = *v;
  }
  auto rate = s.number_or("frame_rate_hz", c.frame_rate_hz, 1e-3, 1e6);
  if (!rate) return rate.error();
  c.frame_rate_hz = *rate;
  for (auto [key, field, lo, hi] : {std::tuple{"packet_size", &c.packet_size, 0, 16384},
                                    std::tuple{"socket_buffer_bytes", &c.socket_buffer_bytes, 0, 1 << 30},
                                    std::tuple{"stream_thread_priority", &c.stream_thread_priority, 0, 99},
                                    std::tuple{"buffer_count", &c.buffer_count, 2, 1024}}) {
    auto v = s.integer_or(key, *field, lo, hi);
    if (!v) return v.error();
    *field = static_cast<int>(*v);
  }
  Status st = c.check();
  if (!st) return st.error().with_context(s.context());
  return c;
}

Status LineScanCameraDevice::configure(const LineScanConfig& config) {
  return run_operation(DeviceOperation::kConfigure, [&]() -> Status {
    Status valid = config.check();
    if (!valid) return valid;
    Status applied = do_configure(config);
    if (applied) config_ = config;
    return applied;
  });
}

Status LineScanCameraDevice::trigger() {
  return run_operation(DeviceOperation::kTrigger, [&]() -> Status {
    if (!config_ || config_->trigger != TriggerSource::kSoftware) {
      return Error(ErrorCode::kInvalidArgument,
                   std::string("setting 'trigger' is ") + (config_ ? to_string(config_->trigger) : "unset") +
                       ": software trigger needs trigger: Software");
    }
    count_trigger();
    return do_software_trigger();
  });
}

}  // namespace lscal::acquire
