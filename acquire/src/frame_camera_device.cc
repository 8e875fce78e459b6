#include "lscal/acquire/frame_camera_device.h"

namespace lscal::acquire {

const char* to_string(FramePixelFormat format) {
  switch (format) {
    case FramePixelFormat::kGrey: return "GREY";
    case FramePixelFormat::kY16: return "Y16";
    case FramePixelFormat::kYuyv: return "YUYV";
    case FramePixelFormat::kMjpeg: return "MJPG";
  }
  return "?";
}

Expected<FramePixelFormat> parse_frame_pixel_format(const std::string& text) {
  if (text == "GREY") return FramePixelFormat::kGrey;
  if (text == "Y16") return FramePixelFormat::kY16;
  if (text == "YUYV") return FramePixelFormat::kYuyv;
  if (text == "MJPG" || text == "MJPEG") return FramePixelFormat::kMjpeg;
  return Error(ErrorCode::kInvalidArgument, "unknown pixel format '" + text + "' (use GREY, Y16, YUYV or MJPG)");
}

Status FrameCameraConfig::check() const {
  auto bad = [](const std::string& key, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, "setting '" + key + "': " + why));
  };
  if (width < 1 || width > 16384) return bad("width", std::to_string(width) + " is outside [1, 16384]");
  if (height < 1 || height > 16384) return bad("height", std::to_string(height) + " is outside [1, 16384]");
  if (!(frame_rate_hz > 0.0 && frame_rate_hz <= 10000.0)) return bad("frame_rate_hz", "must be in (0, 10000]");
  if (buffer_count < 2 || buffer_count > 64) return bad("buffer_count", "must be in [2, 64]");
  return Status::ok();
}

Expected<FrameCameraConfig> FrameCameraConfig::from_settings(const Settings& s) {
  FrameCameraConfig c;
  for (auto [key, field, lo, hi] : {std::tuple{"width", &c.width, 1, 16384}, std::tuple{"height", &c.height, 1, 16384},
                                    std::tuple{"buffer_count", &c.buffer_count, 2, 64}}) {
    auto v = s.integer_or(key, *field, lo, hi);
    if (!v) return v.error();
    *field = static_cast<int>(*v);
  }
  if (s.has("pixel_format")) {
    auto f = parse_frame_pixel_format(s.string_or("pixel_format", ""));
    if (!f) return s.error(ErrorCode::kInvalidArgument, "pixel_format", f.error().message);
    c.pixel_format = *f;
  }
  auto rate = s.number_or("frame_rate_hz", c.frame_rate_hz, 1e-3, 10000.0);
  if (!rate) return rate.error();
  c.frame_rate_hz = *rate;
  auto ext = s.boolean_or("external_trigger", c.external_trigger);
  if (!ext) return ext.error();
  c.external_trigger = *ext;
  return c;
}

Status FrameCameraDevice::configure(const FrameCameraConfig& config) {
  return run_operation(DeviceOperation::kConfigure, [&]() -> Status {
    Status valid = config.check();
    if (!valid) return valid;
    auto applied = do_configure(config);
    if (!applied) return applied.error();
    if (applied->pixel_format != config.pixel_format) {
      return Error(ErrorCode::kUnavailable, std::string("setting 'pixel_format': the device does not offer ") +
                                                to_string(config.pixel_format) + " (it chose " +
                                                to_string(applied->pixel_format) + ")");
    }
    negotiated_ = *applied;
    return Status::ok();
  });
}

}  // namespace lscal::acquire
