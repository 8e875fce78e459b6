// Bad configuration gives a clear error naming the device and the setting.
#include <type_traits>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "lscal/acquire/gpio_line.h"
#include "lscal/acquire/stereo_capture.h"
#include "rig_fixture.h"
#include "support/limits_support.h"

namespace lscal::acquire {
namespace {

using lscal::testing::boundary_values;
using testing::spec;

void expect_mentions(const Error& e, std::initializer_list<const char*> words) {
  for (const char* w : words) EXPECT_NE(e.message.find(w), std::string::npos) << "'" << w << "' not in: " << e.message;
}

const char* kRig = R"(
line_camera:  { backend: simulated, width: 256, lines_per_capture: 4, pixel_format: Mono16, trigger: Line0 }
frame_camera: { backend: simulated, width: 32, height: 24, pixel_format: GREY, external_trigger: true }
trigger:      { backend: in_memory, pulse_width_us: 50 }
button:       { backend: in_memory, debounce_ms: 15 }
status_led:   { backend: in_memory }
)";

TEST(RigConfig, ParsesEveryBlockAndBuildsTheRig) {
  auto config = parse_rig_config(kRig, "rig.yaml");
  ASSERT_TRUE(config) << config.error().message;
  EXPECT_EQ(config->line_camera.backend, "simulated");
  auto line_config = LineScanConfig::from_settings(config->line_camera.settings);
  ASSERT_TRUE(line_config) << line_config.error().message;
  EXPECT_EQ(line_config->pixel_format, LinePixelFormat::kMono16);
  EXPECT_EQ(line_config->lines_per_capture, 4);
  EXPECT_EQ(line_config->trigger, TriggerSource::kLine0);
  auto frame_config = FrameCameraConfig::from_settings(config->frame_camera.settings);
  ASSERT_TRUE(frame_config);
  EXPECT_TRUE(frame_config->external_trigger);
  testing::SimRig rig;
  EXPECT_TRUE(make_line_scan_camera(config->line_camera, rig.context));
  EXPECT_TRUE(make_frame_camera(config->frame_camera, rig.context));
  auto trig = make_trigger_output(config->trigger, rig.context);
  ASSERT_TRUE(trig);
  EXPECT_EQ((*trig)->pulse_width().count(), 50);
  auto button = make_button_input(config->button, rig.context);
  ASSERT_TRUE(button);
  EXPECT_EQ((*button)->debounce().count(), 15000);
  EXPECT_TRUE(make_status_led(config->status_led, rig.context));
}

TEST(RigConfig, StructuralErrorsNameTheFileAndBlock) {
  auto missing = parse_rig_config("line_camera: { backend: simulated }", "rig.yaml");
  ASSERT_FALSE(missing);
  expect_mentions(missing.error(), {"rig.yaml", "frame_camera"});
  auto no_backend = parse_rig_config(std::string(kRig) + "\nextra: {}\n", "rig.yaml");
  ASSERT_FALSE(no_backend);
  expect_mentions(no_backend.error(), {"rig.yaml", "extra"});
  auto broken = parse_rig_config("line_camera: [", "rig.yaml");
  ASSERT_FALSE(broken);
  EXPECT_EQ(broken.error().code, ErrorCode::kParse);
  auto absent = load_rig_config("/nonexistent/rig.yaml");
  ASSERT_FALSE(absent);
  expect_mentions(absent.error(), {"/nonexistent/rig.yaml"});
}

TEST(BadConfig, UnknownPixelFormatNamesDeviceAndSetting) {
  auto c = LineScanConfig::from_settings(Settings("line_camera (aravis 10.0.0.2)", {{"pixel_format", "Mono10p"}}));
  ASSERT_FALSE(c);
  expect_mentions(c.error(), {"line_camera (aravis 10.0.0.2)", "pixel_format", "Mono10p", "Mono8"});
  auto f = FrameCameraConfig::from_settings(Settings("frame_camera (v4l2 /dev/video0)", {{"pixel_format", "NV12"}}));
  ASSERT_FALSE(f);
  expect_mentions(f.error(), {"frame_camera (v4l2 /dev/video0)", "pixel_format", "NV12"});
}

TEST(BadConfig, OutOfRangeAndMalformedValues) {
  auto lines = LineScanConfig::from_settings(Settings("line_camera (x)", {{"lines_per_capture", "0"}}));
  ASSERT_FALSE(lines);
  expect_mentions(lines.error(), {"line_camera (x)", "lines_per_capture", "out of range"});
  auto packet = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_size", "100"}}));
  ASSERT_FALSE(packet);
  expect_mentions(packet.error(), {"line_camera (x)", "packet_size"});
  auto word = LineScanConfig::from_settings(Settings("line_camera (x)", {{"width", "wide"}}));
  ASSERT_FALSE(word);
  expect_mentions(word.error(), {"width", "'wide' is not an integer"});
  auto trig = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger", "Line7"}}));
  ASSERT_FALSE(trig);
  expect_mentions(trig.error(), {"trigger", "Line7"});
  auto resend = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_resend", "sometimes"}}));
  ASSERT_FALSE(resend);
  expect_mentions(resend.error(), {"line_camera (x)", "packet_resend", "'sometimes' is not a boolean"});
  auto no_resend = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_resend", "false"}}));
  ASSERT_TRUE(no_resend) << no_resend.error().message;
  EXPECT_FALSE(no_resend->packet_resend);
  EXPECT_TRUE(LineScanConfig().packet_resend);  // Aravis's default: ask for missing packets again
  auto socket = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_socket", "2"}}));
  ASSERT_FALSE(socket);
  expect_mentions(socket.error(), {"packet_socket", "'2' is not a boolean"});
  auto udp = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_socket", "off"}}));
  ASSERT_TRUE(udp) << udp.error().message;
  EXPECT_FALSE(udp->packet_socket);
}

TEST(LineClockConfig, AScanIsFreeRunningAtALineRateOrEncoderTriggeredOnALine) {
  // An encoder on Line0: a line every 4 pulses of 25 um (TriggerSelector LineStart).
  auto enc = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger", "Line0"}, {"trigger_selector", "LineStart"},
                                                                        {"encoder_divider", "4"}, {"encoder_um_per_tick", "25"}}));
  ASSERT_TRUE(enc) << enc.error().message;
  EXPECT_TRUE(enc->encoder_triggered());
  auto clock = enc->scan_line_clock();
  ASSERT_TRUE(clock) << clock.error().message;
  EXPECT_EQ(clock->kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(clock->encoder_divider, 4);
  EXPECT_DOUBLE_EQ(clock->metres_per_tick, 25e-6);
  // Free running: the line rate is the frame rate times the lines per capture.
  auto free = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger", "FreeRunning"}, {"lines_per_capture", "8"},
                                                                         {"frame_rate_hz", "250"}}));
  ASSERT_TRUE(free) << free.error().message;
  auto time = free->scan_line_clock();
  ASSERT_TRUE(time) << time.error().message;
  EXPECT_EQ(time->kind, LineClock::Kind::kTime);
  EXPECT_DOUBLE_EQ(time->line_rate_hz, 2000);
  // What has no line clock, and what does not make sense, is named.
  LineScanConfig soft;
  soft.trigger = TriggerSource::kSoftware;
  ASSERT_FALSE(soft.scan_line_clock());
  expect_mentions(soft.scan_line_clock().error(), {"setting 'trigger'", "Software"});
  auto no_distance = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger", "Line1"}, {"trigger_selector", "LineStart"}}));
  ASSERT_TRUE(no_distance) << no_distance.error().message;
  ASSERT_FALSE(no_distance->scan_line_clock());
  expect_mentions(no_distance->scan_line_clock().error(), {"encoder_um_per_tick"});
  auto free_line = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger", "FreeRunning"}, {"trigger_selector", "LineStart"}}));
  ASSERT_FALSE(free_line);
  expect_mentions(free_line.error(), {"line_camera (x)", "trigger_selector", "Line0", "FreeRunning"});
  LineScanConfig checked;
  checked.trigger_selector = TriggerSelector::kLineStart;  // trigger Software
  ASSERT_FALSE(checked.check());
  expect_mentions(checked.check().error(), {"trigger_selector", "Software"});
  auto word = LineScanConfig::from_settings(Settings("line_camera (x)", {{"trigger_selector", "EveryLine"}}));
  ASSERT_FALSE(word);
  expect_mentions(word.error(), {"trigger_selector", "EveryLine", "LineStart"});
}

TEST(BadConfig, GpioLineSpecErrors) {
  auto offset = GpioLineSpec::from_settings(Settings("trigger (gpiod)", {{"chip", "gpiochip0"}, {"offset", "-1"}}));
  ASSERT_FALSE(offset);
  expect_mentions(offset.error(), {"trigger (gpiod)", "offset"});
  auto neither = GpioLineSpec::from_settings(Settings("button (gpiod)", {}));
  ASSERT_FALSE(neither);
  expect_mentions(neither.error(), {"button (gpiod)", "chip", "line"});
  auto both = GpioLineSpec::from_settings(Settings("button (gpiod)", {{"chip", "gpiochip0"}, {"offset", "1"}, {"line", "BTN"}}));
  ASSERT_FALSE(both);
  auto no_chip = GpioLineSpec::from_settings(Settings("button (gpiod)", {{"offset", "1"}}));
  ASSERT_FALSE(no_chip);
  expect_mentions(no_chip.error(), {"'chip' is required"});
  auto ok = GpioLineSpec::from_settings(Settings("led (gpiod)", {{"line", "STATUS"}, {"active_low", "yes"}}));
  ASSERT_TRUE(ok);
  EXPECT_TRUE(ok->active_low);
  EXPECT_EQ(ok->describe(), "\"STATUS\"");
}

TEST(BadConfig, UnknownBackendAndSettingsAreNamed) {
  testing::SimRig rig;
  auto b = make_line_scan_camera(spec("line_camera", "pylon"), rig.context);
  ASSERT_FALSE(b);
  expect_mentions(b.error(), {"line_camera", "pylon", "simulated"});
  auto typo = make_line_scan_camera(spec("line_camera", "simulated", {{"widht", "10"}}), rig.context);
  ASSERT_FALSE(typo);
  expect_mentions(typo.error(), {"line_camera (simulated)", "widht", "unknown setting"});
  auto no_renderer = make_line_scan_camera(spec("line_camera", "simulated"), BackendContext{});
  ASSERT_FALSE(no_renderer);
  expect_mentions(no_renderer.error(), {"line_camera (simulated)", "renderer"});
  auto debounce = make_button_input(spec("button", "in_memory", {{"debounce_ms", "5000"}}), rig.context);
  ASSERT_FALSE(debounce);
  expect_mentions(debounce.error(), {"button (in_memory)", "debounce_ms"});
  auto list = make_line_scan_camera(spec("line_camera", "simulated", {{"drop_triggers", "2,x"}}), rig.context);
  ASSERT_FALSE(list);
  expect_mentions(list.error(), {"drop_triggers", "'x'"});
}

// Each numeric setting has one table entry (NumericSetting): from_settings() and check() accept
// exactly the same values, and both refusals name the setting and its allowed range.
template <typename Config>
void expect_reader_and_check_agree(const char* device) {
  for (const NumericSetting<Config>& entry : Config::numeric_settings()) {
    for (double value : boundary_values(entry.limits)) {
      const std::string text = Limits::text(value);
      SCOPED_TRACE(std::string(entry.key) + " = " + text);
      auto read = Config::from_settings(Settings(device, {{entry.key, text}}));
      Config set;
      std::visit(
          [&](auto field) {
            if constexpr (std::is_same_v<decltype(field), int Config::*>) set.*field = static_cast<int>(value);
            else set.*field = value;
          },
          entry.field);
      const Status checked = set.check();
      EXPECT_EQ(read.has_value(), entry.limits.allows(value));
      EXPECT_EQ(checked.is_ok(), entry.limits.allows(value));
      if (read) continue;
      const std::string range = entry.limits.requirement();
      expect_mentions(read.error(), {device, entry.key, range.c_str(), "out of range"});
      expect_mentions(checked.error(), {entry.key, range.c_str()});
    }
  }
}

TEST(BadConfig, EveryNumericSettingHasOneRangeForTheReaderAndTheCheck) {
  expect_reader_and_check_agree<LineScanConfig>("line_camera (x)");
  expect_reader_and_check_agree<FrameCameraConfig>("frame_camera (x)");
  // The packet size allows 0 (the camera's default) besides [576, 16384].
  auto packet = LineScanConfig::from_settings(Settings("line_camera (x)", {{"packet_size", "575"}}));
  ASSERT_FALSE(packet);
  expect_mentions(packet.error(), {"setting 'packet_size': must be in [576, 16384], or 0 (camera default) (575 is out of range)"});
  // GPIO offsets and the stereo capture's timeouts (lscald reads those with the same limits).
  for (double offset : boundary_values(GpioLineSpec::kOffsetLimits)) {
    auto read = GpioLineSpec::from_settings(Settings("trigger (gpiod)", {{"chip", "gpiochip0"}, {"offset", Limits::text(offset)}}));
    GpioLineSpec set{"gpiochip0", static_cast<int>(offset), "", false};
    EXPECT_EQ(read.has_value(), GpioLineSpec::kOffsetLimits.allows(offset)) << offset;
    EXPECT_EQ(set.check("trigger (gpiod)").is_ok(), GpioLineSpec::kOffsetLimits.allows(offset)) << offset;
  }
  StereoCaptureOptions skew;
  skew.max_free_running_skew = std::chrono::milliseconds(0);
  const Status s = skew.check();
  ASSERT_FALSE(s);
  expect_mentions(s.error(), {"max_free_running_skew_ms", "must be in [1, 10000]"});
}

#ifndef LSCAL_WITH_ARAVIS
TEST(BadConfig, HardwareBackendNotBuiltSaysHowToEnableIt) {
  auto b = make_line_scan_camera(spec("line_camera", "aravis", {{"address", "10.0.0.2"}}));
  ASSERT_FALSE(b);
  expect_mentions(b.error(), {"aravis", "LSCAL_WITH_ARAVIS=ON"});
}
#endif

}  // namespace
}  // namespace lscal::acquire
