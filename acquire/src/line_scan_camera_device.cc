#include "lscal/acquire/line_scan_camera_device.h"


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

const char* to_string(TriggerSelector selector) {
  return selector == TriggerSelector::kLineStart ? "LineStart" : "FrameStart";
}

Expected<TriggerSelector> parse_trigger_selector(const std::string& text) {
  if (text == "FrameStart") return TriggerSelector::kFrameStart;
  if (text == "LineStart") return TriggerSelector::kLineStart;
  return Error(ErrorCode::kInvalidArgument, "unknown trigger selector '" + text + "' (use FrameStart or LineStart)");
}

std::span<const NumericSetting<LineScanConfig>> LineScanConfig::numeric_settings() {
  using C = LineScanConfig;
  static const NumericSetting<C> table[] = {
      {"width", &C::width, Limits::closed(1, 65535)},
      {"lines_per_capture", &C::lines_per_capture, Limits::closed(1, 65535)},
      {"exposure_us", &C::exposure_us, Limits::above(0)},
      {"gain", &C::gain, Limits::at_least(0)},
      {"line_rate_hz", &C::line_rate_hz, Limits::above(0)},
      {"frame_rate_hz", &C::frame_rate_hz, Limits::closed(1e-3, 1e6)},
      {"packet_size", &C::packet_size, Limits::closed(576, 16384).or_also(0, "camera default")},
      {"socket_buffer_bytes", &C::socket_buffer_bytes, Limits::closed(0, 1 << 30)},
      {"stream_thread_priority", &C::stream_thread_priority, Limits::closed(0, 99)},
      {"buffer_count", &C::buffer_count, Limits::closed(2, 1024)},
      {"encoder_divider", &C::encoder_divider, Limits::closed(1, 65535)},
      {"encoder_um_per_tick", &C::encoder_um_per_tick, Limits::closed(0, 1e6)},
  };
  return table;
}

Status LineScanConfig::check() const {
  if (Status s = check_numeric_settings(numeric_settings(), *this); !s) return s;
  if (trigger_selector == TriggerSelector::kLineStart && trigger != TriggerSource::kLine0 && trigger != TriggerSource::kLine1 &&
      trigger != TriggerSource::kLine2)
    return Error(ErrorCode::kInvalidArgument, std::string("setting 'trigger_selector': LineStart (an encoder triggers each line) needs "
                                                          "trigger Line0, Line1 or Line2, not ") + to_string(trigger));
  return Status::ok();
}

Expected<LineClock> LineScanConfig::scan_line_clock() const {
  LineClock clock;
  if (encoder_triggered()) {
    if (!(encoder_um_per_tick > 0))
      return Error(ErrorCode::kInvalidArgument, "setting 'encoder_um_per_tick': an encoder-triggered scan needs the belt travel per "
                                                "encoder edge (micrometres) to record its line clock");
    clock.kind = LineClock::Kind::kEncoder;
    clock.metres_per_tick = encoder_um_per_tick * 1e-6;
    clock.encoder_divider = encoder_divider;
    return clock;
  }
  if (trigger != TriggerSource::kFreeRunning)
    return Error(ErrorCode::kInvalidArgument, std::string("setting 'trigger': a scan's lines need a clock: FreeRunning (a line rate) or "
                                                          "an encoder (trigger_selector LineStart), not ") + to_string(trigger));
  clock.kind = LineClock::Kind::kTime;
  clock.line_rate_hz = line_rate_hz ? *line_rate_hz : frame_rate_hz * lines_per_capture;
  return clock;
}

Expected<LineScanConfig> LineScanConfig::from_settings(const Settings& s) {
  LineScanConfig c;
  if (Status st = read_numeric_settings(s, numeric_settings(), c); !st) return st.error();
  if (s.has("pixel_format")) {
    auto f = parse_line_pixel_format(s.string_or("pixel_format", ""));
    if (!f) return s.error(ErrorCode::kInvalidArgument, "pixel_format", f.error().message);
    c.pixel_format = *f;
  }
  for (auto [key, field] : {std::pair{"packet_resend", &LineScanConfig::packet_resend}, std::pair{"packet_socket", &LineScanConfig::packet_socket}}) {
    auto r = s.boolean_or(key, c.*field);
    if (!r) return r.error();
    c.*field = *r;
  }
  if (s.has("trigger")) {
    auto t = parse_trigger_source(s.string_or("trigger", ""));
    if (!t) return s.error(ErrorCode::kInvalidArgument, "trigger", t.error().message);
    c.trigger = *t;
  }
  if (s.has("trigger_selector")) {
    auto t = parse_trigger_selector(s.string_or("trigger_selector", ""));
    if (!t) return s.error(ErrorCode::kInvalidArgument, "trigger_selector", t.error().message);
    c.trigger_selector = *t;
    if (c.encoder_triggered() && c.trigger != TriggerSource::kLine0 && c.trigger != TriggerSource::kLine1 && c.trigger != TriggerSource::kLine2)
      return s.error(ErrorCode::kInvalidArgument, "trigger_selector",
                     std::string("LineStart (an encoder triggers each line) needs trigger Line0, Line1 or Line2, not ") + to_string(c.trigger));
  }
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
