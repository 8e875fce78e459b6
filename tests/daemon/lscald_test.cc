// lscald and lscalctl as processes, the way the unit and the demo run them: a full simulated
// session through lscalctl (the simulated operator following the guidance), calibrated headless, checked against the simulated truth within its
// own 3 sigma, a scan of the simulated conveyor whose motion is within 3 sigma of its truth, then
// replayed (the scan byte for byte) and calibrated headless to the same result; and the failure modes: bad config, bad requests,
// a second daemon on the same socket, a full session directory, refused operations.
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "daemon_fixture.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_directory.h"
#include "lscal/daemon/config.h"
#include "lscal/daemon/control_client.h"
#include "lscal/daemon/rig_devices.h"
#include "process_fixture.h"
#include "scan_compare.h"

namespace lscal::daemon {
namespace {

using testing::ctl;
using testing::DaemonProcess;
using testing::ProcessRun;
using testing::reply_of;
using testing::run;
using testing::ScratchDir;
using testing::write_simulated_config;

TEST(Lscald, BadConfigExitsWithTheKeyNamed) {
  ScratchDir dir("badcfg");
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) { n["quality"]["max_sigma_v0_px"] = "lots"; });
  ProcessRun r = run(std::string(LSCALD_PATH) + " --config " + config.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("quality.max_sigma_v0_px: expected a number"), std::string::npos) << r.output;
  r = run(std::string(LSCALD_PATH) + " --config " + (dir.path() / "missing.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot open"), std::string::npos) << r.output;
}

TEST(Lscald, SecondDaemonOnTheSameSocketIsRefused) {
  ScratchDir dir("second");
  const auto config = write_simulated_config(dir.path());
  DaemonProcess first(config, dir.path() / "first.log");
  ASSERT_TRUE(first.wait_ready(dir.path() / "lscald.sock")) << testing::read_text(dir.path() / "first.log");
  ProcessRun second = run(std::string(LSCALD_PATH) + " --config " + config.string());
  EXPECT_EQ(second.exit_code, 3) << second.output;
  EXPECT_NE(second.output.find("in use: another lscald is running"), std::string::npos) << second.output;
  // The first one still serves.
  ProcessRun status = run(ctl(dir.path() / "lscald.sock") + "status");
  EXPECT_EQ(status.exit_code, 0) << status.output;
  EXPECT_EQ(first.stop(), 0);
}

TEST(Lscald, StaleSocketFileIsReplaced) {
  ScratchDir dir("stale");
  const auto config = write_simulated_config(dir.path());
  {
    // A socket file left behind by a killed daemon: bound, never listening.
    int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, (dir.path() / "lscald.sock").c_str(), sizeof addr.sun_path - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ::close(fd);
  }
  DaemonProcess d(config, dir.path() / "d.log");
  ASSERT_TRUE(d.wait_ready(dir.path() / "lscald.sock")) << testing::read_text(dir.path() / "d.log");
  struct stat st{};
  ASSERT_EQ(::stat((dir.path() / "lscald.sock").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
}

TEST(Lscald, BadRequestsGetErrorObjectsAndTheDaemonSurvives) {
  ScratchDir dir("badreq");
  const auto config = write_simulated_config(dir.path());
  DaemonProcess d(config, dir.path() / "d.log");
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(dir.path() / "d.log");

  auto c = ControlClient::connect(socket);
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->send_line("this is not json").is_ok());
  auto m = c->read_message(std::chrono::seconds(10));
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["error"]["code"], "bad_request");
  ASSERT_TRUE(c->send_line(R"({"id": 9, "cmd": "new-session", "name": "../escape"})").is_ok());
  m = c->read_message(std::chrono::seconds(10));
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["id"], 9);
  EXPECT_NE((*m)["error"]["message"].get<std::string>().find("path separators"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "escape"));
  ASSERT_TRUE(c->send_line(R"({"cmd": "teleport"})").is_ok());
  m = c->read_message(std::chrono::seconds(10));
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["error"]["code"], "unknown_command");

  // An oversized line: refused, connection closed.
  auto big = ControlClient::connect(socket);
  ASSERT_TRUE(big);
  ASSERT_TRUE(big->send_line(std::string(200000, 'x')).is_ok());
  m = big->read_message(std::chrono::seconds(10));
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ((*m)["error"]["code"], "request_too_long");
  m = big->read_message(std::chrono::seconds(10));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::kUnavailable);  // closed by the daemon

  // Refused in the current state: capture before any session.
  ProcessRun r = run(ctl(socket) + "capture");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("capture refused in state Idle"), std::string::npos) << r.output;
  // lscalctl's own usage errors never reach the daemon.
  r = run(ctl(socket) + "new-session");
  EXPECT_EQ(r.exit_code, 2) << r.output;

  r = run(ctl(socket) + "status");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(reply_of(r)["result"]["state"], "Idle");
  EXPECT_EQ(d.stop(), 0);
}

TEST(Lscald, FullSessionDirectoryIsRefusedClearly) {
  ScratchDir dir("full");
  // More free space demanded than any test machine has: the session root counts as full.
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) { n["min_free_mb"] = 1 << 30; });
  DaemonProcess d(config, dir.path() / "d.log");
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(dir.path() / "d.log");
  ProcessRun r = run(ctl(socket) + "new-session s1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is full"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "sessions/s1"));
  ProcessRun dup = run(ctl(socket) + "status");
  EXPECT_EQ(reply_of(dup)["result"]["state"], "Idle");
}

// A Mono12 line camera delivers 12-bit values in 16-bit images: the session records so (format
// version 2), or every reader would take the paper for dark 16-bit data.
TEST(Lscald, Mono12LineCameraSessionsRecordTwelveSignificantBits) {
  ScratchDir dir("mono12");
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) { n["devices"]["line_camera"]["pixel_format"] = "Mono12"; });
  DaemonProcess d(config, dir.path() / "d.log");
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(dir.path() / "d.log");
  ProcessRun r = run(ctl(socket) + "new-session s12");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto manifest = nlohmann::json::parse(testing::read_text(dir.path() / "sessions/s12/session.json"));
  EXPECT_EQ(manifest.at("format_version"), 2);
  EXPECT_EQ(manifest.at("capture").at("bit_depth"), 16);
  EXPECT_EQ(manifest.at("capture").at("line_significant_bits"), 12);
  EXPECT_EQ(manifest.at("capture").at("frame_significant_bits"), 0);  // GREY: the container's 8
  EXPECT_EQ(d.stop(), 0);
}

TEST(Lscald, LostTriggerFailsOneCaptureAndTheDaemonStaysArmed) {
  ScratchDir dir("lost");
  // The frame camera ignores the first trigger (the simulated backend's fault plan): that pair times
  // out. The next frame is waited for however long the machine takes to render it.
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) {
    n["devices"]["frame_camera"]["drop_triggers"] = "1";
    n["capture"]["frame_timeout_ms"] = 1000;
    n["calibration"]["auto"] = false;
  });
  DaemonProcess d(config, dir.path() / "d.log");
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(dir.path() / "d.log");
  ASSERT_EQ(run(ctl(socket) + "new-session lost").exit_code, 0);
  ProcessRun r = run(ctl(socket) + "capture");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(reply_of(r)["error"]["code"], "failed") << r.output;
  ProcessRun status = run(ctl(socket) + "status");
  EXPECT_EQ(reply_of(status)["result"]["state"], "Armed") << status.output;
  r = run(ctl(socket) + "capture");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(reply_of(r)["result"]["quality"]["pose"], "p1");  // the failed pair was not stored
  EXPECT_EQ(d.stop(), 0);
}

// The rig file of `config` with the simulated truth as its calibration (no static poses: the scan
// alone is under test), so lscald's check after a scan computes the motion at once.
void write_truth_rig_file(const std::filesystem::path& config) {
  auto c = load_daemon_config(config);
  ASSERT_TRUE(c) << c.error().message;
  auto pattern = load_pattern(c->pattern_file.string());
  ASSERT_TRUE(pattern) << pattern.error().message;
  const SimulatedRig truth = simulated_truth(c->simulation, *pattern);
  RigFile rig = simulated_rig_file(truth, c->rig_id);
  rig.calibration = RigCalibration{};
  rig.calibration->camera = truth.line_camera;
  rig.calibration->session = "simulated-truth";
  std::ofstream(c->rig_file) << rig_to_yaml(rig);
}

// An lscald and the encoder scan it recorded.
struct RecordedEncoderScan {
  std::unique_ptr<DaemonProcess> daemon;  // still running: the test queries it
  nlohmann::json reply;
  ScanDirectory recorded;
};

// Starts lscald on `config` (in `dir`) with the simulated truth as its rig file's calibration, so
// that its check after a scan computes the motion at once, records one scan of the simulated belt
// into a new session `session` and checks what every encoder scan there gives: complete, 600 lines,
// none lost, 6 frames, scan.json's encoder clock (2 pulses of 200 um per line).
void record_encoder_scan(const std::filesystem::path& config, const std::filesystem::path& dir, const std::string& session,
                         RecordedEncoderScan& out) {
  ASSERT_NO_FATAL_FAILURE(write_truth_rig_file(config));
  out.daemon = std::make_unique<DaemonProcess>(config, dir / "d.log");
  const auto socket = dir / "lscald.sock";
  ASSERT_TRUE(out.daemon->wait_ready(socket)) << testing::read_text(dir / "d.log");
  nlohmann::json& reply = out.reply;
  ScanDirectory& recorded = out.recorded;
  ASSERT_EQ(run(ctl(socket) + "new-session " + session).exit_code, 0);
  ProcessRun r = run(ctl(socket) + "scan");
  ASSERT_EQ(r.exit_code, 0) << r.output << testing::read_text(dir / "d.log");
  reply = reply_of(r)["result"];
  EXPECT_EQ(reply["status"], "complete") << reply.dump();
  EXPECT_EQ(reply["lines"], 600);
  EXPECT_EQ(reply["lost_lines"], 0) << reply["losses"].dump();
  EXPECT_EQ(reply["frames"], 6);
  EXPECT_EQ(reply["frames_missing"], 0);
  auto loaded = load_scan_directory((dir / "sessions" / session / "scans/s001").string());
  ASSERT_TRUE(loaded) << loaded.error().message;
  recorded = std::move(*loaded);
  EXPECT_EQ(recorded.clock.kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(recorded.clock.encoder_divider, 2);
  EXPECT_DOUBLE_EQ(recorded.clock.metres_per_tick, 200e-6);
  EXPECT_EQ(recorded.lost_lines(), 0);
}

// The scan's along-track travel per encoder pulse against the belt's truth (lscalctl status):
// within 3 sigma. Returns {value, sigma, truth} for the test's figure.
std::array<double, 3> expect_travel_per_pulse_within_three_sigma(const std::filesystem::path& socket, const nlohmann::json& motion) {
  const auto truth = reply_of(run(ctl(socket) + "status"))["result"]["truth"]["conveyor"];
  EXPECT_TRUE(truth.contains("along_track_mm_per_tick")) << truth.dump();
  if (!truth.contains("along_track_mm_per_tick")) return {0, 0, 0};
  const double per_tick = motion["along_track_mm_per_tick"]["value"], sigma = motion["along_track_mm_per_tick"]["sigma"];
  const double true_per_tick = truth["along_track_mm_per_tick"];
  EXPECT_GT(sigma, 0.0);
  EXPECT_LT(std::abs(per_tick - true_per_tick), 3 * sigma) << per_tick << " +- " << sigma << " mm per pulse, truth " << true_per_tick;
  return {per_tick, sigma, true_per_tick};
}

// An encoder scan (scan.line_clock encoder) on the simulated rig: the simulated line camera set to
// LineStart on Line1 for the scan, its encoder input driven by the simulated belt under the
// conveyor, whose speed varies by +-20 % over the scan (0.8 m/s mean, period 0.3 s: one period in
// the 600 lines); 2 pulses of 200 um per line. The rig file holds the simulated truth as its
// calibration (no static poses: the scan alone is under test), so lscald's check after the scan
// computes the motion at once. The scan records an encoder clock, loses no line, tags its frames
// at their lines, and its along-track travel per encoder pulse is within 3 sigma of the belt's
// truth while its frames' times show the speed vary; lscal calibrate-motion's summary and report
// give the same per-pulse figure.
TEST(Lscald, EncoderScanOnAVaryingBeltRecordsTheEncoderClockAndItsTravelPerPulse) {
  ScratchDir dir("encoder");
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) {
    testing::use_encoder_scans(n);
    n["simulation"]["conveyor"]["speed_variation"] = 0.2;
    n["simulation"]["conveyor"]["variation_period_s"] = 0.3;
    n["calibration"]["auto"] = false;
  });
  // scan.json: the encoder's clock, not a line rate; the frames at their trigger lines.
  RecordedEncoderScan e;
  ASSERT_NO_FATAL_FAILURE(record_encoder_scan(config, dir.path(), "enc1", e));
  const auto socket = dir.path() / "lscald.sock";
  const nlohmann::json& scan = e.reply;
  const ScanDirectory& recorded = e.recorded;
  ASSERT_EQ(recorded.triggers.size(), 6u);
  for (size_t k = 0; k < recorded.triggers.size(); ++k) EXPECT_EQ(recorded.triggers[k].line, 50 + 100 * static_cast<int>(k));
  // Every 100 lines took a varying time: the belt's speed varied, the lines followed its travel.
  double shortest = 1e300, longest = 0;
  for (size_t k = 1; k < recorded.triggers.size(); ++k) {
    const double dt = (recorded.triggers[k].timestamp_ns - recorded.triggers[k - 1].timestamp_ns) * 1e-9;
    shortest = std::min(shortest, dt);
    longest = std::max(longest, dt);
  }
  EXPECT_GT(longest / shortest, 1.15) << "100 lines took " << shortest << " .. " << longest << " s";

  // The motion, through the rig file's calibration: usable, the encoder's outputs, within 3 sigma.
  const auto motion = scan["motion"];
  ASSERT_TRUE(motion["usable"].get<bool>()) << motion.dump();
  EXPECT_EQ(motion["line_clock"]["kind"], "encoder");
  EXPECT_FALSE(motion.contains("square_pixel_line_rate_hz")) << "an encoder scan has no line rate to recommend";
  const auto [per_tick, sigma, true_per_tick] = expect_travel_per_pulse_within_three_sigma(socket, motion);
  const auto truth = reply_of(run(ctl(socket) + "status"))["result"]["truth"]["conveyor"];
  EXPECT_NEAR(motion["along_track_mm_per_line"]["value"].get<double>(), 2 * per_tick, 1e-12);
  for (int i = 0; i < 3; ++i) {
    const double v = motion["velocity_mm_per_line"][i]["value"], sigma_v = motion["velocity_mm_per_line"][i]["sigma"];
    EXPECT_LT(std::abs(v - truth["velocity_mm_per_line"][i].get<double>()), 3 * sigma_v) << "V[" << i << "]";
  }
  EXPECT_EQ(motion["encoder_divider_for_square_pixels"], std::lround(truth["square_pixel_encoder_divider"].get<double>()));
  const std::string advice = motion["advice"];
  EXPECT_NE(advice.find("mm per encoder pulse"), std::string::npos) << advice;
  EXPECT_NE(advice.find("encoder divider"), std::string::npos) << advice;
  EXPECT_EQ(advice.find("lines/s"), std::string::npos) << advice;
  // The summary lscal calibrate prints (and lscalctl calibrate's motions carry) says it too.
  EXPECT_NE(motion["summary"].get<std::string>().find("encoder clock (2 pulses per line): along-track"), std::string::npos)
      << motion["summary"];
  std::printf("encoder scan: along-track %.6f +- %.6f mm per pulse (truth %.6f, %.2f sigma); 100 lines in %.4f .. %.4f s\n", per_tick,
              sigma, true_per_tick, std::abs(per_tick - true_per_tick) / sigma, shortest, longest);

  // Headless: lscal calibrate-motion on the session prints the same per-pulse travel and writes it
  // in the report's motion section.
  const auto html = dir.path() / "motion.html";
  const ProcessRun headless = run(std::string(LSCAL_PATH) + " calibrate-motion " + (dir.path() / "sessions/enc1").string() + " --rig " +
                                  (dir.path() / "rig.yaml").string() + " --report " + html.string());
  EXPECT_EQ(headless.exit_code, 0) << headless.output;
  EXPECT_NE(headless.output.find("along-track per encoder pulse"), std::string::npos) << headless.output;
  const std::string report = testing::read_text(html);
  EXPECT_NE(report.find("along-track travel per encoder pulse (2 per line)"), std::string::npos);
  EXPECT_NE(report.find("Set the encoder divider to"), std::string::npos);
  EXPECT_EQ(e.daemon->stop(), 0);
}

// An encoder scan with the shipped line camera: the real Aravis backend on the simulated GigE
// camera, set for the scan to LineStart on its Line1 (encoder_line, driven by the simulated belt's
// encoder) with TriggerDivider 2, while the trigger output pulses its Line0 for the frames. No line
// is lost, scan.json holds the encoder's clock, and the along-track travel per encoder pulse is
// within 3 sigma of the belt's truth.
TEST(Lscald, EncoderScanWithTheShippedGigeCameraRecordsItsTravelPerPulse) {
  if (!testing::fake_gige_camera_usable()) GTEST_SKIP() << "the shipped line camera needs Aravis and a private network namespace";
  ScratchDir dir("gigeenc");
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) {
    testing::use_encoder_scan_clock(n);
    n["calibration"]["auto"] = false;
  });
  {
    auto c = load_daemon_config(config);
    ASSERT_TRUE(c) << c.error().message;
    ASSERT_EQ(c->devices.line_camera.backend, "aravis") << "not the shipped line camera";
    ASSERT_EQ(c->devices.line_camera.settings.string_or("simulated_camera", ""), "true");
  }
  RecordedEncoderScan e;
  ASSERT_NO_FATAL_FAILURE(record_encoder_scan(config, dir.path(), "gige", e));
  const auto socket = dir.path() / "lscald.sock";
  const nlohmann::json& scan = e.reply;

  const auto motion = scan["motion"];
  ASSERT_TRUE(motion["usable"].get<bool>()) << motion.dump();
  EXPECT_EQ(motion["line_clock"]["kind"], "encoder");
  const auto [per_tick, sigma, true_per_tick] = expect_travel_per_pulse_within_three_sigma(socket, motion);
  std::printf("encoder scan on the simulated GigE camera: along-track %.6f +- %.6f mm per pulse (truth %.6f, %.2f sigma)\n", per_tick,
              sigma, true_per_tick, std::abs(per_tick - true_per_tick) / sigma);
  EXPECT_EQ(e.daemon->stop(), 0);
}

TEST(Lscald, GuidedSessionCalibratesWithinThreeSigmaAndReplaysToTheSameResult) {
  ScratchDir dir("session");
  // The shipped guided operator: paper poses until the guidance can advise, then its advice.
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) { n["calibration"]["auto"] = false; });
  DaemonProcess d(config, dir.path() / "d.log");
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(dir.path() / "d.log");
  ProcessRun r = run(ctl(socket) + "new-session sim1");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  int accepted = 0, followed = 0;
  bool enough = false;
  constexpr int kMaxPoses = 12;
  for (int i = 0; i < kMaxPoses && !enough; ++i) {
    r = run(ctl(socket) + "capture");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto result = reply_of(r)["result"];
    const auto q = result["quality"];
    if (q["accepted"].get<bool>()) ++accepted;
    else ADD_FAILURE() << "pose " << i + 1 << " rejected: " << q.dump();
    enough = result["progress"].value("enough", false);
    if (!enough && result["operator"].value("source", "") == "advice") ++followed;
    // Before three good poses there is no estimate to advise from: the operator shows the list.
    if (i < 2) {
      EXPECT_EQ(result["operator"].value("source", ""), "list") << result.dump();
    }
  }
  EXPECT_TRUE(enough) << "the guidance never said enough in " << kMaxPoses << " poses";
  EXPECT_GE(followed, 1) << "the operator never followed the guidance";
  ASSERT_GE(accepted, 4);
  std::printf("guided operator: enough after %d poses (%d placed by the guidance's advice)\n", accepted, followed);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sessions/sim1/journal.jsonl"));

  r = run(ctl(socket) + "calibrate");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 5) << r.output;
  const auto result = reply_of(r)["result"];
  ASSERT_TRUE(result.contains("f_px")) << r.output;
  const double f = result["f_px"], v0 = result["v0_px"];
  const double sf = result["sigma_f_px"], sv = result["sigma_v0_px"];
  EXPECT_GT(sf, 0.0);
  EXPECT_LT(std::abs(f - 5000.0), 3.0 * sf) << "f = " << f << " +- " << sf;
  EXPECT_LT(std::abs(v0 - 1024.0), 3.0 * sv) << "v0 = " << v0 << " +- " << sv;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sessions/sim1/report.html"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sessions/sim1/result.json"));
  if (result["quality_passed"].get<bool>()) {
    EXPECT_TRUE(result["rig_updated"].get<bool>());
    EXPECT_NE(testing::read_text(dir.path() / "rig.yaml").find("calibration"), std::string::npos);
  }

  // A scan of the simulated conveyor into the same session (issue 14): the LED shows scanning
  // while it records; the events and the reply report its lines, losses and frames; its motion,
  // checked at once through the rig file's new calibration, is within 3 sigma of the conveyor's
  // truth (sigmas with the static calibration's uncertainty).
  ASSERT_TRUE(result["rig_updated"].get<bool>()) << "no calibration in the rig file: the scan's motion cannot be checked";
  auto watcher = ControlClient::connect(socket);
  ASSERT_TRUE(watcher);
  ASSERT_TRUE(watcher->call({{"cmd", "watch"}}, std::chrono::seconds(10)));
  r = run(ctl(socket) + "scan --no-wait");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  nlohmann::json scan, led_while_scanning;
  bool scan_started = false;
  for (int i = 0; i < 200 && scan.is_null(); ++i) {
    auto m = watcher->read_message(std::chrono::seconds(30));
    ASSERT_TRUE(m) << m.error().message;
    const std::string event = m->value("event", "");
    if (event == "scan_started") scan_started = true;
    if (event == "state" && (*m)["data"]["state"] == "Scanning") led_while_scanning = reply_of(run(ctl(socket) + "status"))["result"]["led"];
    if (event == "scan") scan = (*m)["data"];
  }
  EXPECT_TRUE(scan_started);
  EXPECT_EQ(led_while_scanning, "scanning");
  ASSERT_FALSE(scan.is_null());
  EXPECT_EQ(scan["status"], "complete") << scan.dump();
  EXPECT_EQ(scan["lines"], 600);
  EXPECT_EQ(scan["lost_lines"], 0) << scan["losses"].dump();
  EXPECT_EQ(scan["frames"], 6);
  EXPECT_EQ(scan["frames_missing"], 0);
  const auto motion = scan["motion"];
  ASSERT_TRUE(motion["usable"].get<bool>()) << motion.dump();
  EXPECT_EQ(motion["frames_used"], 6);
  EXPECT_TRUE(motion["static_uncertainty_included"].get<bool>());
  EXPECT_TRUE(std::filesystem::exists(motion["rectified_image"].get<std::string>()));
  const auto truth = reply_of(run(ctl(socket) + "status"))["result"];
  EXPECT_EQ(truth["last_scan"]["scan"], "s001");
  EXPECT_NE(truth["led"], "scanning");
  for (int i = 0; i < 3; ++i) {
    const double v = motion["velocity_mm_per_line"][i]["value"], sigma_v = motion["velocity_mm_per_line"][i]["sigma"];
    const double t = truth["truth"]["conveyor"]["velocity_mm_per_line"][i];
    EXPECT_GT(sigma_v, 0.0);
    EXPECT_LT(std::abs(v - t), 3 * sigma_v) << "V[" << i << "] = " << v << " +- " << sigma_v << ", truth " << t;
  }
  const double along = motion["along_track_mm_per_line"]["value"];
  EXPECT_LT(std::abs(along - truth["truth"]["conveyor"]["along_track_mm_per_line"].get<double>()),
            3 * motion["along_track_mm_per_line"]["sigma"].get<double>());

  // lscalctl calibrate includes the scan's motion; replay and headless lscal calibrate give the same.
  r = run(ctl(socket) + "calibrate");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 5) << r.output;
  const auto live = reply_of(r)["result"];
  EXPECT_NEAR(live["f_px"].get<double>(), f, 1e-9 * f);
  ASSERT_EQ(live["motions"].size(), 1u) << live.dump();
  ASSERT_TRUE(live["motions"][0]["usable"].get<bool>()) << live["motions"][0].dump();
  EXPECT_NE(testing::read_text(dir.path() / "sessions/sim1/report.html").find("rectified-s001.png"), std::string::npos);
  const auto live_v = live["motions"][0]["velocity_mm_per_line"];

  ProcessRun replay = run(ctl(socket) + "replay sim1");
  ASSERT_TRUE(replay.exit_code == 0 || replay.exit_code == 5) << replay.output;
  const auto again = reply_of(replay)["result"];
  EXPECT_EQ(again["replayed_from"], "sim1");
  EXPECT_NEAR(again["f_px"].get<double>(), f, 1e-6 * f);
  EXPECT_NEAR(again["v0_px"].get<double>(), v0, 1e-6 * std::max(1.0, v0));
  EXPECT_EQ(again["accepted_views"], result["accepted_views"]);
  EXPECT_FALSE(again["rig_updated"].get<bool>());
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sessions/sim1-replay/report.html"));
  ASSERT_EQ(again["motions"].size(), 1u) << again.dump();
  for (int i = 0; i < 3; ++i) {
    const double v = live_v[i]["value"], sigma_v = live_v[i]["sigma"];
    EXPECT_NEAR(again["motions"][0]["velocity_mm_per_line"][i]["value"].get<double>(), v, 1e-3 * sigma_v) << "V[" << i << "]";
    EXPECT_NEAR(again["motions"][0]["velocity_mm_per_line"][i]["sigma"].get<double>(), sigma_v, 1e-3 * sigma_v) << "V[" << i << "]";
  }
  // The replayed scan went through the replay cameras and the scan recorder (session_work.h
  // replay_scan): it is the recorded one, chunk for chunk, frame for frame, byte for byte.
  auto recorded_scan = load_scan_directory((dir.path() / "sessions/sim1/scans/s001").string());
  auto replayed_scan = load_scan_directory((dir.path() / "sessions/sim1-replay/scans/s001").string());
  ASSERT_TRUE(recorded_scan && replayed_scan) << (recorded_scan ? replayed_scan.error().message : recorded_scan.error().message);
  lscal::testing::expect_same_scan(*recorded_scan, *replayed_scan);
  // Headless: lscal calibrate on the session directory prints "V = (x +- sx, y +- sy, z +- sz)" in
  // mm/line (6 decimals): the replayed session's equals the recorded session's and the live result.
  const auto headless_v = [&](const char* session) {
    const ProcessRun headless = run(std::string(LSCAL_PATH) + " calibrate " + (dir.path() / "sessions" / session).string());
    EXPECT_TRUE(headless.exit_code == 0 || headless.exit_code == 3) << headless.output;
    const size_t v_at = headless.output.find("V = (");
    EXPECT_NE(v_at, std::string::npos) << headless.output;
    std::array<std::pair<double, double>, 3> v{};
    std::istringstream in(v_at == std::string::npos ? std::string() : headless.output.substr(v_at + 5));
    for (auto& [value, sigma] : v) {
      std::string pm, unit;
      in >> value >> pm >> sigma >> unit;
      EXPECT_EQ(pm, "+-") << headless.output;
    }
    return v;
  };
  const auto headless_recorded = headless_v("sim1"), headless_replayed = headless_v("sim1-replay");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(headless_replayed[i].first, headless_recorded[i].first, 1.5e-6) << "V[" << i << "]";
    EXPECT_NEAR(headless_replayed[i].second, headless_recorded[i].second, 1.5e-6) << "V[" << i << "]";
    EXPECT_NEAR(headless_replayed[i].first, live_v[i]["value"].get<double>(), 1.5e-6) << "V[" << i << "]";
    EXPECT_NEAR(headless_replayed[i].second, live_v[i]["sigma"].get<double>(), 1.5e-6) << "V[" << i << "]";
  }

  // Verify mode against the calibration just stored (with its covariance): the same rig passes.
  // Two captures in a verify session, each verified as it is accepted (as a button press is).
  ASSERT_TRUE(result["rig_updated"].get<bool>()) << "the calibration did not reach the rig file: nothing to verify against";
  r = run(ctl(socket) + "new-session ver1 --verify");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(reply_of(r)["result"]["mode"], "verify");
  nlohmann::json status;
  for (int pose = 1; pose <= 2; ++pose) {
    r = run(ctl(socket) + "capture");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // The pose's verification runs on the worker (state Calibrating: the next capture waits for it).
    for (int i = 0; i < 400; ++i) {
      status = reply_of(run(ctl(socket) + "status"))["result"];
      if (status["state"] == "Armed" && status.contains("verification") && status["verification"]["poses"] == pose) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ASSERT_TRUE(status.contains("verification")) << status.dump();
  EXPECT_EQ(status["mode"], "verify");
  EXPECT_EQ(status["verification"]["verdict"], "pass") << status["verification"].dump();
  EXPECT_EQ(status["led"], "on");
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "sessions/ver1/verification.json"));

  // The stored calibration moved by 10 px in v0 (about 10 of its sigma): the same poses now say
  // recalibrate, lscalctl verify exits 6 and the LED shows the error pattern.
  {
    const double v0_stored = YAML::LoadFile((dir.path() / "rig.yaml").string())["calibration"]["v0_px"].as<double>();
    std::string text = testing::read_text(dir.path() / "rig.yaml");
    const size_t at = text.find("v0_px:", text.find("\ncalibration:"));
    ASSERT_NE(at, std::string::npos) << text;
    const size_t end = text.find_first_of(",}\n", at);
    text.replace(at, end - at, "v0_px: " + std::to_string(v0_stored + 10.0));
    std::ofstream(dir.path() / "rig.yaml") << text;
  }
  r = run(ctl(socket) + "verify");
  EXPECT_EQ(r.exit_code, 6) << r.output;
  const auto moved = reply_of(r)["result"];
  EXPECT_EQ(moved["verdict"], "recalibrate") << moved.dump();
  EXPECT_FALSE(moved["moved"].is_null()) << moved.dump();
  status = reply_of(run(ctl(socket) + "status"))["result"];
  EXPECT_EQ(status["verification"]["verdict"], "recalibrate");
  EXPECT_EQ(status["led"], "error");
  EXPECT_EQ(d.stop(), 0);
}

}  // namespace
}  // namespace lscal::daemon
