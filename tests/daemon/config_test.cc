// Configuration validation: the shipped files load, and every kind of mistake gives an error that
// names the file and the key.
#include <cmath>

#include <gtest/gtest.h>

#include "daemon_fixture.h"
#include "lscal/daemon/config.h"
#include "support/limits_support.h"

namespace lscal::daemon {
namespace {

using testing::ScratchDir;
using testing::write_simulated_config;

TEST(DaemonConfig, ShippedSimulatedConfigLoads) {
  ScratchDir dir("config");
  ::setenv("STATE_DIRECTORY", (dir.path() / "state").c_str(), 1);
  ::setenv("RUNTIME_DIRECTORY", (dir.path() / "run").c_str(), 1);
  auto c = load_daemon_config(testing::source_dir() / "config/simulated.yaml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->control.socket, dir.path() / "run/lscald.sock");
  EXPECT_EQ(c->session_root, dir.path() / "state/sessions");
  EXPECT_EQ(c->pattern_file, testing::source_dir() / "config/patterns/li2016-simulation.yaml");
  EXPECT_EQ(c->devices.line_camera.backend, "aravis");  // on the in-process fake GigE camera
  EXPECT_EQ(c->devices.line_camera.settings.string_or("simulated_camera", ""), "true");
  EXPECT_TRUE(c->simulation.enabled);
  EXPECT_EQ(c->control.mode, 0660u);
  EXPECT_EQ(c->simulation.poses.size(), 10u);
  EXPECT_TRUE(c->simulation.guided);
  // Scans: 600 lines at 2000 lines/s of a conveyor moving 800 mm/s (0.4 mm per line).
  EXPECT_EQ(c->scan.lines, 600);
  EXPECT_EQ(c->scan.line_rate_hz, 2000.0);
  EXPECT_EQ(c->scan.board.inner_cols, 9);
  EXPECT_EQ(c->scan.chunk_compression, 1);
  EXPECT_EQ(c->scan.max_frame_skew_ms, 0.0);
  EXPECT_DOUBLE_EQ(c->scan.board.square, 0.02);
  EXPECT_EQ(c->simulation.conveyor_speed_mm_per_s, 800.0);
  EXPECT_NEAR(c->simulation.conveyor_direction[0], 0.995 / std::sqrt(0.995 * 0.995 + 0.05 * 0.05 + 0.087 * 0.087), 1e-12);
  // No mm target in the shipped file (guidance.position_mm: 0): the sigma targets guide.
  EXPECT_FALSE(c->guidance.accuracy.set());
  EXPECT_DOUBLE_EQ(c->guidance.accuracy.working_distance_m, 1.0);
  // The operator's hold tolerance: the file states the defaults.
  EXPECT_DOUBLE_EQ(c->guidance.hold_tolerance_distance_m, GuidanceOptions{}.hold_tolerance_distance_m);
  EXPECT_DOUBLE_EQ(c->guidance.hold_tolerance_tilt_deg, GuidanceOptions{}.hold_tolerance_tilt_deg);
  // The web console: off, on this machine only, its token in the state directory, the installed page.
  EXPECT_FALSE(c->web.enabled);
  EXPECT_EQ(c->web.address, "127.0.0.1");
  EXPECT_EQ(c->web.token_file, dir.path() / "state/web-token");
  EXPECT_TRUE(std::filesystem::exists(c->web.assets / "index.html")) << c->web.assets;
}

TEST(DaemonConfig, UnsetStateDirectoryIsNamed) {
  ::unsetenv("STATE_DIRECTORY");
  ::setenv("RUNTIME_DIRECTORY", "/tmp", 1);
  auto c = load_daemon_config(testing::source_dir() / "config/simulated.yaml");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("session_root: uses $STATE_DIRECTORY"), std::string::npos) << c.error().message;
}

TEST(DaemonConfig, RigExampleParsesUpToItsHardwareBackends) {
  ::setenv("STATE_DIRECTORY", "/tmp", 1);
  ::setenv("RUNTIME_DIRECTORY", "/tmp", 1);
  // The example names hardware backends; the parser accepts them (the factory checks the build).
  auto c = load_daemon_config(testing::source_dir() / "config/rig.example.yaml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->devices.line_camera.backend, "aravis");
  EXPECT_EQ(c->control.group, "lscal");
  EXPECT_EQ(c->stereo.frame_sync, acquire::FrameSync::kFreeRunningNearest);
}

struct BadConfig {
  const char* what;
  std::function<void(YAML::Node&)> edit;
  const char* message_contains;
};

TEST(DaemonConfig, MistakesNameTheKey) {
  const BadConfig cases[] = {
      {"unknown top-level key", [](YAML::Node& n) { n["sesion_root"] = "/tmp"; }, "sesion_root: unknown key"},
      {"missing pattern", [](YAML::Node& n) { n.remove("pattern_file"); }, "pattern_file: missing"},
      {"missing devices", [](YAML::Node& n) { n.remove("devices"); }, "devices: missing"},
      {"device block missing", [](YAML::Node& n) { n["devices"].remove("button"); }, "button"},
      {"wrong type", [](YAML::Node& n) { n["quality"]["min_accepted_views"] = "three"; }, "quality.min_accepted_views: expected an integer"},
      {"out of range", [](YAML::Node& n) { n["guidance"]["target_v0_px"] = -1; }, "guidance.target_v0_px: must be in"},
      {"mm target out of range", [](YAML::Node& n) { n["guidance"]["position_mm"] = -0.1; }, "guidance.position_mm: must be"},
      {"working distance out of range", [](YAML::Node& n) { n["guidance"]["working_distance_m"] = 0; }, "guidance.working_distance_m: must be"},
      {"hold tolerance out of range", [](YAML::Node& n) { n["guidance"]["hold_tolerance_tilt_deg"] = 45; }, "guidance.hold_tolerance_tilt_deg: must be in"},
      {"bad mode", [](YAML::Node& n) { n["control"]["mode"] = "0666"; }, "control.mode: must not give access to others"},
      {"rate limit out of range", [](YAML::Node& n) { n["control"]["max_requests_per_s"] = 0; }, "control.max_requests_per_s: must be in"},
      {"bad mode text", [](YAML::Node& n) { n["control"]["mode"] = "rw"; }, "control.mode: expected an octal mode"},
      {"bad sync", [](YAML::Node& n) { n["capture"]["frame_sync"] = "maybe"; }, "capture.frame_sync: expected 'triggered'"},
      {"bad pose", [](YAML::Node& n) { n["simulation"]["poses"] = std::vector<int>{1, 11}; }, "simulation.poses: pose 11"},
      {"no simulation", [](YAML::Node& n) { n.remove("simulation"); }, "simulation: missing"},
      {"bad operator", [](YAML::Node& n) { n["simulation"]["operator"] = "random"; }, "simulation.operator: must be 'guided'"},
      {"jitter out of range", [](YAML::Node& n) { n["simulation"]["jitter"]["rotation_deg"] = 45; }, "simulation.jitter.rotation_deg: must be in"},
      {"not a map", [](YAML::Node& n) { n["capture"] = 3; }, "capture: expected a map"},
      {"unknown nested key", [](YAML::Node& n) { n["calibration"]["automatic"] = true; }, "calibration.automatic: unknown key"},
      {"web address not IPv4", [](YAML::Node& n) { n["web"]["address"] = "rig.local"; }, "web.address: 'rig.local' is not an IPv4 address"},
      {"web port out of range", [](YAML::Node& n) { n["web"]["port"] = 70000; }, "web.port: must be in"},
      {"web host name", [](YAML::Node& n) { n["web"]["hostnames"] = std::vector<std::string>{"a b"}; }, "web.hostnames: 'a b' is not a host name"},
      {"web unknown key", [](YAML::Node& n) { n["web"]["tls"] = true; }, "web.tls: unknown key"},
      {"web rate out of range", [](YAML::Node& n) { n["web"]["max_requests_per_s"] = 0; }, "web.max_requests_per_s: must be in"},
      {"scan too short", [](YAML::Node& n) { n["scan"]["lines"] = 1; }, "scan.lines: must be in"},
      {"scan unknown key", [](YAML::Node& n) { n["scan"]["encoders"] = true; }, "scan.encoders: unknown key"},
      {"scan board", [](YAML::Node& n) { n["scan"]["board"]["square_mm"] = 0; }, "scan.board.square_mm: must be in"},
      {"scan compression", [](YAML::Node& n) { n["scan"]["chunk_compression"] = 6; }, "scan.chunk_compression: must be in [0, 1]"},
      {"scan skew", [](YAML::Node& n) { n["scan"]["max_frame_skew_ms"] = -1; }, "scan.max_frame_skew_ms: must be in"},
      {"scan skew text", [](YAML::Node& n) { n["scan"]["max_frame_skew_ms"] = "soon"; }, "scan.max_frame_skew_ms: expected a number"},
      {"conveyor along the view plane", [](YAML::Node& n) { n["simulation"]["conveyor"]["direction"] = std::vector<double>{0, 1, 0}; },
       "simulation.conveyor.direction: must be 3 numbers"},
      {"conveyor speed", [](YAML::Node& n) { n["simulation"]["conveyor"]["speed_mm_per_s"] = 0; }, "simulation.conveyor.speed_mm_per_s: must be in"},
  };
  for (const BadConfig& c : cases) {
    SCOPED_TRACE(c.what);
    ScratchDir dir("badconfig");
    const auto path = write_simulated_config(dir.path(), c.edit);
    auto config = load_daemon_config(path);
    ASSERT_FALSE(config);
    EXPECT_NE(config.error().message.find(path.string()), std::string::npos) << config.error().message;
    EXPECT_NE(config.error().message.find(c.message_contains), std::string::npos) << config.error().message;
  }
}

// Where the config fills options that have a check() of their own, the reader uses the options'
// limits: it accepts exactly the values check() accepts, and its refusal names the file, the key
// and the allowed range.
TEST(DaemonConfig, ReaderAndTheOptionsCheckAgreeOnEveryRange) {
  using Stereo = acquire::StereoCaptureOptions;
  struct Case {
    const char* block;
    const char* key;
    Limits limits;
    bool integer;
    std::function<Status(double)> check;  // the options' check() with the value set
  };
  const auto ms = [](double v) { return std::chrono::milliseconds(static_cast<int64_t>(v)); };
  const Case cases[] = {
      {"capture", "line_timeout_ms", Stereo::kTimeoutMsLimits, true, [&](double v) { Stereo o; o.line_timeout = ms(v); return o.check(); }},
      {"capture", "frame_timeout_ms", Stereo::kTimeoutMsLimits, true, [&](double v) { Stereo o; o.frame_timeout = ms(v); return o.check(); }},
      {"capture", "max_free_running_skew_ms", Stereo::kSkewMsLimits, true, [&](double v) { Stereo o; o.max_free_running_skew = ms(v); return o.check(); }},
      {"quality", "min_accepted_views", QualityOptions::kMinAcceptedViewsLimits, true,
       [](double v) { QualityOptions o; o.min_accepted_views = static_cast<int>(v); return o.check(); }},
      {"quality", "max_variance_factor", QualityOptions::kMaxVarianceFactorLimits, false,
       [](double v) { QualityOptions o; o.max_variance_factor = v; return o.check(); }},
      {"quality", "max_sigma_f_relative", QualityOptions::kMaxSigmaFRelativeLimits, false,
       [](double v) { QualityOptions o; o.max_sigma_f_relative = v; return o.check(); }},
      {"quality", "max_sigma_v0_px", QualityOptions::kMaxSigmaV0PxLimits, false,
       [](double v) { QualityOptions o; o.max_sigma_v0_px = v; return o.check(); }},
      {"guidance", "target_f_relative", GuidanceOptions::kTargetFRelativeLimits, false,
       [](double v) { GuidanceOptions o; o.target_f_relative = v; return o.check(); }},
      {"guidance", "target_v0_px", GuidanceOptions::kTargetV0PxLimits, false,
       [](double v) { GuidanceOptions o; o.target_v0_px = v; return o.check(); }},
      {"simulation", "blur_sigma_px", RenderOptions::kBlurSigmaPxLimits, false,
       [](double v) { RenderOptions o; o.blur_sigma_px = v; return o.check(); }},
      {"simulation", "read_noise_dn", RenderOptions::kReadNoiseDnLimits, false,
       [](double v) { RenderOptions o; o.read_noise_dn = v; return o.check(); }},
  };
  for (const Case& c : cases) {
    for (double value : lscal::testing::boundary_values(c.limits)) {
      const std::string field = std::string(c.block) + "." + c.key;
      SCOPED_TRACE(field + " = " + Limits::text(value));
      ScratchDir dir("ranges");
      const auto path = write_simulated_config(dir.path(), [&](YAML::Node& n) {
        if (c.integer) n[c.block][c.key] = static_cast<int64_t>(value);
        else n[c.block][c.key] = value;
      });
      auto config = load_daemon_config(path);
      const Status checked = c.check(value);
      EXPECT_EQ(config.has_value(), c.limits.allows(value)) << (config ? "" : config.error().message);
      EXPECT_EQ(checked.is_ok(), c.limits.allows(value));
      if (config) continue;
      const std::string range = c.limits.requirement();
      EXPECT_NE(config.error().message.find(path.string() + ": " + field + ": " + range), std::string::npos) << config.error().message;
      EXPECT_NE(checked.error().message.find(range), std::string::npos) << checked.error().message;
    }
  }
}

// --- Encoder scans (scan: { line_clock: encoder, encoder: {...} }) ----------------------------
//
// The base: the simulated rig with acquire's simulated line camera, the encoder's in-memory line,
// and an encoder on Line1, 2 pulses per line of 200 um (OnTheSimulatedGigeCamera: the shipped one).
// Each mistake below is one edit of it; the error names the file, the field and what to do, as the
// line camera's own rules (LineScanConfig::check(), scan_line_clock()) refuse it.
class EncoderScanConfig : public ::testing::Test {
 protected:
  Expected<DaemonConfig> load(const std::function<void(YAML::Node&)>& edit = {}) {
    path_ = write_simulated_config(dir_.path(), [&](YAML::Node& n) {
      testing::use_encoder_scans(n);
      if (edit) edit(n);
    });
    return load_daemon_config(path_);
  }
  void expect_error(const std::function<void(YAML::Node&)>& edit, const std::vector<std::string>& needles) {
    auto c = load(edit);
    ASSERT_FALSE(c) << "a wrong encoder scan configuration loaded";
    EXPECT_NE(c.error().message.find(path_.string() + ": "), std::string::npos) << c.error().message << "\n lacks the file";
    for (const auto& n : needles) EXPECT_NE(c.error().message.find(n), std::string::npos) << c.error().message << "\n lacks: " << n;
  }
  ScratchDir dir_{"encoder"};
  std::filesystem::path path_;
};

TEST_F(EncoderScanConfig, AScanSwitchesTheLineCameraToLineStartOnTheEncodersInput) {
  auto c = load();
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->scan.line_clock, ScanConfig::LineClock::kEncoder);
  auto capture = acquire::LineScanConfig::from_settings(c->devices.line_camera.settings);
  ASSERT_TRUE(capture) << capture.error().message;
  // Static poses keep the capture trigger (Line0, FrameStart); a scan is LineStart on Line1.
  EXPECT_EQ(capture->trigger, acquire::TriggerSource::kLine0);
  EXPECT_FALSE(capture->encoder_triggered());
  const acquire::LineScanConfig scan = c->scan.line_camera(*capture);
  EXPECT_TRUE(scan.encoder_triggered());
  EXPECT_EQ(scan.trigger, acquire::TriggerSource::kLine1);
  EXPECT_EQ(scan.lines_per_capture, capture->lines_per_capture);
  auto clock = scan.scan_line_clock();
  ASSERT_TRUE(clock) << clock.error().message;
  EXPECT_EQ(clock->kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(clock->encoder_divider, 2);
  EXPECT_DOUBLE_EQ(clock->metres_per_tick, 200e-6);
  // The default stays free running at line_rate_hz (frame rate line_rate_hz / lines_per_capture).
  ScanConfig free_running;
  const acquire::LineScanConfig f = free_running.line_camera(*capture);
  EXPECT_EQ(f.trigger, acquire::TriggerSource::kFreeRunning);
  auto time_clock = f.scan_line_clock();
  ASSERT_TRUE(time_clock) << time_clock.error().message;
  EXPECT_EQ(time_clock->kind, LineClock::Kind::kTime);
  EXPECT_DOUBLE_EQ(time_clock->line_rate_hz, free_running.line_rate_hz);
}

TEST_F(EncoderScanConfig, WithoutTheTravelPerPulse) {
  expect_error([](YAML::Node& n) { n["scan"]["encoder"].remove("um_per_tick"); },
               {"scan.encoder.um_per_tick: ", "belt travel per encoder edge", "set um_per_tick to the belt travel per encoder pulse"});
}
TEST_F(EncoderScanConfig, OnAnInputTheCameraHasNot) {
  expect_error([](YAML::Node& n) { n["scan"]["encoder"]["trigger"] = "Line7"; },
               {"scan.encoder.trigger: ", "'Line7'", "Line0, Line1 or Line2", "the camera input the encoder is wired to"});
}
TEST_F(EncoderScanConfig, OnTheSoftwareTrigger) {
  expect_error([](YAML::Node& n) { n["scan"]["encoder"]["trigger"] = "Software"; },
               {"scan.encoder.trigger: ", "LineStart", "not Software", "set trigger to the input (Line0, Line1 or Line2) the encoder is wired to"});
}
TEST_F(EncoderScanConfig, DividerOutOfRange) {
  expect_error([](YAML::Node& n) { n["scan"]["encoder"]["divider"] = 0; }, {"scan.encoder.divider: must be in [1, 65535]"});
}
TEST_F(EncoderScanConfig, LineClockEncoderWithoutTheEncoder) {
  expect_error([](YAML::Node& n) { n["scan"].remove("encoder"); }, {"scan.encoder: missing", "trigger", "divider", "um_per_tick"});
}
TEST_F(EncoderScanConfig, AnEncoderBlockOnAFreeRunningScan) {
  expect_error([](YAML::Node& n) { n["scan"]["line_clock"] = "free_running"; }, {"scan.encoder: ", "line_clock is free_running", "set line_clock: encoder"});
}
TEST_F(EncoderScanConfig, UnknownLineClock) {
  expect_error([](YAML::Node& n) { n["scan"]["line_clock"] = "belt"; }, {"scan.line_clock: 'belt'", "free_running", "encoder"});
}
TEST_F(EncoderScanConfig, SimulatedRigWithoutTheEncodersLine) {
  expect_error([](YAML::Node& n) { n["devices"]["line_camera"].remove("encoder_line"); },
               {"devices.line_camera.encoder_line: missing", "encoder_line: encoder"});
  expect_error([](YAML::Node& n) { n["devices"]["line_camera"]["encoder_line"] = "trigger"; },
               {"devices.line_camera.encoder_line: 'trigger' is the trigger_line"});
}
// The shipped line camera, the simulated GigE camera: the encoder on its Line1 (encoder_line)
// loads; Line0 (trigger_line, the trigger output's wire), Line2 (nothing wired) and an
// encoder_line that is the trigger_line cannot work and are refused by name, with the fix.
TEST_F(EncoderScanConfig, OnTheSimulatedGigeCamera) {
  const auto shipped = [](YAML::Node& n) {
    YAML::Node file = YAML::LoadFile((testing::source_dir() / "config/simulated.yaml").string());
    n["devices"]["line_camera"] = file["devices"]["line_camera"];
  };
  auto c = load(shipped);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->devices.line_camera.backend, "aravis");
  EXPECT_EQ(c->scan.encoder.trigger, acquire::TriggerSource::kLine1);
  expect_error(
      [&](YAML::Node& n) {
        shipped(n);
        n["scan"]["encoder"]["trigger"] = "Line0";
      },
      {"scan.encoder.trigger: Line0", "trigger_line 'trigger', which the trigger output pulses", "set trigger: Line1"});
  expect_error(
      [&](YAML::Node& n) {
        shipped(n);
        n["scan"]["encoder"]["trigger"] = "Line2";
      },
      {"scan.encoder.trigger: Line2", "nothing is wired", "encoder_line 'encoder'", "set trigger: Line1"});
  expect_error(
      [&](YAML::Node& n) {
        shipped(n);
        n["devices"]["line_camera"]["encoder_line"] = "trigger";
      },
      {"devices.line_camera.encoder_line: 'trigger' is the trigger_line"});
}

TEST(DaemonConfig, UnreadableYamlIsAParseError) {
  auto c = parse_daemon_config("control: [unclosed", "x.yaml", "/tmp");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, ErrorCode::kParse);
  EXPECT_NE(c.error().message.find("x.yaml"), std::string::npos);
}

}  // namespace
}  // namespace lscal::daemon
