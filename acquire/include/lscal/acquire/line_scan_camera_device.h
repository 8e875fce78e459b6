// The line-scan camera device kind: a GigE Vision line-scan camera (or a stand-in) whose
// captures are `lines_per_capture` sensor lines, started by a software or hardware trigger.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "lscal/acquire/camera_device.h"
#include "lscal/acquire/settings.h"
#include "lscal/calib/model/scan_model.h"

namespace lscal::acquire {

// Delivered images: Mono8 CV_8UC1; Mono12, Mono12Packed and Mono16 CV_16UC1 (12-bit values
// 0..4095 unpacked, not scaled). On the wire Mono12 takes 2 bytes per pixel and Mono12Packed
// (GigE Vision's layout) 3 bytes per 2 pixels.
enum class LinePixelFormat { kMono8, kMono12, kMono12Packed, kMono16 };
const char* to_string(LinePixelFormat format);
Expected<LinePixelFormat> parse_line_pixel_format(const std::string& text);
int bytes_per_pixel(LinePixelFormat format);  // of the delivered image
size_t wire_bytes_per_line(LinePixelFormat format, int width);

enum class TriggerSource { kFreeRunning, kSoftware, kLine0, kLine1, kLine2 };
const char* to_string(TriggerSource source);
Expected<TriggerSource> parse_trigger_source(const std::string& text);

// What one trigger starts (GenICam TriggerSelector): a whole capture of lines_per_capture lines
// (FrameStart), or one line (LineStart: an encoder on Line0..2 triggers each line, a capture
// completes after lines_per_capture of them).
enum class TriggerSelector { kFrameStart, kLineStart };
const char* to_string(TriggerSelector selector);
Expected<TriggerSelector> parse_trigger_selector(const std::string& text);

struct LineScanConfig {
  int width = 2048;              // sensor pixels read out (GenICam Width)
  int lines_per_capture = 1;     // GenICam Height: lines in one capture
  LinePixelFormat pixel_format = LinePixelFormat::kMono8;
  std::optional<double> exposure_us;   // unset: keep the camera's value
  std::optional<double> gain;          // GainRaw / Gain units of the camera; unset: keep
  TriggerSource trigger = TriggerSource::kSoftware;  // one capture per trigger (FrameStart)
  TriggerSelector trigger_selector = TriggerSelector::kFrameStart;  // LineStart: needs trigger Line0..2
  int encoder_divider = 1;             // LineStart: a line every encoder_divider rising edges
  double encoder_um_per_tick = 0;      // LineStart: belt travel per encoder edge (micrometres; 0 = unknown)
  std::optional<double> line_rate_hz;  // AcquisitionLineRate, if the camera has it
  double frame_rate_hz = 1000.0;       // AcquisitionFrameRate cap (free running, and the fake's timer)
  int packet_size = 0;                 // GVSP packet size in bytes; 0 = camera/auto
  int socket_buffer_bytes = 0;         // fixed receive socket buffer (capped by net.core.rmem_max); 0 = Aravis's (the system default)
  // Realtime (SCHED_RR, arv_make_thread_realtime) priority of the driver's stream thread, and one
  // below it for the thread that copies buffers out; if refused, nice -10; 0 = normal scheduling.
  int stream_thread_priority = 0;
  bool packet_resend = true;           // ask the camera to resend missing GVSP packets (Aravis's default)
  // Receive through an AF_PACKET ring (Aravis's default where the process may open one, i.e. with
  // CAP_NET_RAW: 32 MiB of kernel ring, socket_buffer_bytes does not apply) or, false, the UDP socket.
  bool packet_socket = true;
  int buffer_count = 16;               // buffers in the pool

  // The numeric settings and their limits, read by from_settings() and checked by check().
  static std::span<const NumericSetting<LineScanConfig>> numeric_settings();
  Status check() const;  // errors name the setting and its range
  static Expected<LineScanConfig> from_settings(const Settings& settings);
  // True for an encoder-triggered camera (LineStart on Line0..2).
  bool encoder_triggered() const { return trigger_selector == TriggerSelector::kLineStart; }
  // A scan's line clock (lscal/calib/model/scan_model.h) with this configuration: LineStart: an
  // encoder clock (encoder_um_per_tick, encoder_divider; an error without encoder_um_per_tick);
  // FreeRunning: a time clock at line_rate_hz, else frame_rate_hz x lines_per_capture. Errors:
  // a software or FrameStart line trigger (no fixed line clock), naming the setting.
  Expected<LineClock> scan_line_clock() const;
};

class LineScanCameraDevice : public CameraDevice {
 public:
  // Open or Configured (not streaming): applies `config`; a camera that refuses a feature gives
  // an error naming the feature.
  Status configure(const LineScanConfig& config);
  // Streaming with trigger == kSoftware: requests one capture.
  Status trigger();
  const std::optional<LineScanConfig>& config() const { return config_; }

 protected:
  explicit LineScanCameraDevice(std::string name, size_t queue_capacity = 64)
      : CameraDevice(std::move(name), queue_capacity) {}
  virtual Status do_configure(const LineScanConfig& config) = 0;
  virtual Status do_software_trigger() = 0;

 private:
  std::optional<LineScanConfig> config_;
};

}  // namespace lscal::acquire
