// report.html: self-contained, names the rejected pose, and renders in headless Chromium to a
// screenshot that is not blank.
#include "lscal/calib/session/report.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lscal/calib/simulate/scan_features.h"
#include "support/session_support.h"

namespace lscal {
namespace {

TEST(Report, IsSelfContainedAndHasEverySection) {
  const auto sim = testing::simulated_session_result(true);
  const std::string html = render_report_html(sim.result, sim.poses);
  for (const char* section : {"Parameters", "Correlation matrix", "Per-view residuals", "Residuals along the sensor",
                              "Pose coverage", "Line profiles", "Warnings", "Quality checks"})
    EXPECT_NE(html.find(std::string("<h2>") + section), std::string::npos) << section;
  // No scripts, no external resources (the only URL is the SVG namespace, which is never fetched).
  for (const char* forbidden : {"<script", "src=", "href=", "@import", "url("}) EXPECT_EQ(html.find(forbidden), std::string::npos) << forbidden;
  std::string rest = html;
  for (size_t at; (at = rest.find("http://www.w3.org/2000/svg")) != std::string::npos;) rest.erase(at, 26);
  EXPECT_EQ(rest.find("http"), std::string::npos);
  // The rejected pose is named, with its reason, and the threshold is drawn.
  EXPECT_NE(html.find("M4 (rejected)"), std::string::npos);
  EXPECT_NE(html.find(sim.result.calibration.rejected.at(0).reason.substr(0, 30)), std::string::npos);
  EXPECT_NE(html.find("stroke-dasharray"), std::string::npos);
  EXPECT_NE(html.find("High residual view"), std::string::npos);
  // One profile per pose, with its edges labelled.
  EXPECT_NE(html.find("<h3>M8"), std::string::npos);
  EXPECT_NE(html.find(">L6</text>"), std::string::npos);
}

TEST(Report, EscapesText) {
  auto sim = testing::simulated_session_result(false);
  sim.result.session = "<b>evil</b> & co";
  const std::string html = render_report_html(sim.result, sim.poses);
  EXPECT_EQ(html.find("<b>evil</b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;evil&lt;/b&gt; &amp; co"), std::string::npos);
}

// The motion section on a simulated scan (features with noise, 12 triggers): the numbers it shows
// are the estimate's, within a few sigma of the truth, beside the frames-only estimate.
struct MotionCell {
  double value = std::nan(""), sigma = std::nan("");
};
// Column `col` (0: joint, 1: frames only) of the row data-quantity='key'.
MotionCell motion_cell(const std::string& html, const std::string& key, int col) {
  const size_t row = html.find("<tr data-quantity='" + key + "'>");
  if (row == std::string::npos) return {};
  const std::string tr = html.substr(row, html.find("</tr>", row) - row);
  // Cells "<td class='n'>V</td>" or "<td class='n'>V &plusmn; S</td>" (V, S numbers), in order;
  // parsed by hand: std::regex trips g++ 12's -Wmaybe-uninitialized in the ASan build (-O1).
  auto number = [](const std::string& t, double* out) {
    if (t.empty() || t.find_first_not_of("-0123456789.e+") != std::string::npos) return false;
    *out = std::stod(t);
    return true;
  };
  static const std::string kOpen = "<td class='n'>", kPm = " &plusmn; ";
  int k = 0;
  for (size_t at = tr.find(kOpen); at != std::string::npos; at = tr.find(kOpen, at + 1)) {
    const size_t start = at + kOpen.size(), end = tr.find("</td>", start);
    if (end == std::string::npos) break;
    const std::string text = tr.substr(start, end - start);
    const size_t pm = text.find(kPm);
    MotionCell c;
    if (!number(text.substr(0, pm), &c.value)) continue;
    if (pm != std::string::npos && !number(text.substr(pm + kPm.size()), &c.sigma)) continue;
    if (k++ == col) return c;
  }
  return {};
}

ReportMotion simulated_motion(const LineClock& clock, ScanGeometry* truth) {
  const CalibrationState rig = motion_rig();
  *truth = motion_truth(rig);
  std::mt19937_64 rng(7);
  const ScanObservations obs = simulate_scan_features(rig, *truth, evenly_spread_triggers(12, 2400), {0.1, 0.1, 0.2}, &rng);
  auto est = calibrate_motion(rig, obs, MotionOptions{});
  EXPECT_TRUE(est) << est.error().message;
  ReportMotion r;
  r.scan = "scans/<belt> & 1";
  r.joint = est->joint;
  r.frames_only = est->frames_only;
  r.options = est->options;
  r.noise_estimated = est->noise_estimated;
  r.outputs.clock = clock;
  r.outputs.speed_m_per_s = 0.5;
  r.outputs.working_distance_m = 1.0;
  r.rectified_image = "out/metric.png";
  r.sigma_map = "out/sigma.tiff";
  return r;
}

TEST(Report, MotionSectionShowsTheEstimateAgainstTheTruth) {
  LineClock clock;
  clock.line_rate_hz = 5000;
  ScanGeometry truth;
  ReportMotion m = simulated_motion(clock, &truth);
  // How the scan's frames were paired (ScanDirectory::frame_pairing_text), said in the section.
  m.frame_pairing = "frames paired with the pulses by timestamp (the frame camera streams; largest skew 2.50 ms), each at the "
                    "scan line exposed at its own time (up to 7.38 lines from its pulse's)";
  const auto sim = testing::simulated_session_result(false);
  const std::string html = render_report_html(sim.result, sim.poses, {m});
  ASSERT_NE(html.find("<h2>Motion: scans/&lt;belt&gt; &amp; 1</h2>"), std::string::npos);
  EXPECT_NE(html.find("<p>Trigger frames: frames paired with the pulses by timestamp (the frame camera streams; largest skew 2.50 ms), "
                      "each at the scan line exposed at its own time"),
            std::string::npos);
  EXPECT_NE(html.find("out/metric.png"), std::string::npos);
  EXPECT_NE(html.find("out/sigma.tiff"), std::string::npos);
  EXPECT_NE(html.find("estimated from the joint fit's residuals"), std::string::npos);
  // The truth's outputs, without covariance.
  MotionCalibration exact;
  exact.geometry = truth;
  auto t = motion_outputs(exact, m.outputs);
  ASSERT_TRUE(t) << t.error().message;
  const char* axis[3] = {"V_x", "V_y", "V_z"};
  for (int i = 0; i < 3; ++i) {
    const MotionCell j = motion_cell(html, axis[i], 0), f = motion_cell(html, axis[i], 1);
    ASSERT_TRUE(std::isfinite(j.value) && j.sigma > 0) << axis[i];
    ASSERT_TRUE(std::isfinite(f.value) && f.sigma > 0) << axis[i];
    EXPECT_NEAR(j.value, 1e3 * truth.velocity[i], 5 * j.sigma) << axis[i];
    EXPECT_NEAR(f.value, 1e3 * truth.velocity[i], 5 * f.sigma) << axis[i];
    EXPECT_NEAR(j.sigma, 1e3 * m.joint.stddev(i), 0.06 * j.sigma) << axis[i];  // two significant digits
  }
  // The joint estimate uses the scan corners as well: more precise in V_x than the frames alone.
  EXPECT_LT(motion_cell(html, "V_x", 0).sigma, motion_cell(html, "V_x", 1).sigma);
  struct Row {
    const char* key;
    const Quantity& truth;
  };
  for (const Row& r : {Row{"along_track", t->along_track_mm_per_line}, Row{"across_track", t->across_track_mm_per_px},
                       Row{"across_track_at_distance", t->across_track_at_distance_mm_per_px}, Row{"shear", t->shear_deg},
                       Row{"line_rate", t->square_pixel_line_rate_hz}}) {
    const MotionCell j = motion_cell(html, r.key, 0);
    ASSERT_TRUE(std::isfinite(j.value)) << r.key;
    // A sigma printed as 0 (below the printed digits) leaves the printed precision.
    const double tol = std::max(5 * (std::isfinite(j.sigma) ? j.sigma : 0.0), 2e-7 * std::abs(j.value) + 0.05);
    EXPECT_NEAR(j.value, r.truth.value, tol) << r.key;
  }
  char rate[64];
  std::snprintf(rate, sizeof rate, "Set the line rate to <b>%.1f Hz</b>", motion_cell(html, "line_rate", 0).value);
  EXPECT_NE(html.find(rate), std::string::npos);
}

TEST(Report, MotionSectionGivesTheEncoderDivider) {
  LineClock clock;
  clock.kind = LineClock::Kind::kEncoder;
  clock.metres_per_tick = 2.5e-5;
  clock.encoder_divider = 4;
  ScanGeometry truth;
  const ReportMotion m = simulated_motion(clock, &truth);
  const std::string html = render_motion_report_html("belt", {m});
  MotionCalibration exact;
  exact.geometry = truth;
  auto t = motion_outputs(exact, m.outputs);
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(html.find("data-quantity='line_rate'"), std::string::npos);
  const MotionCell d = motion_cell(html, "encoder_divider", 0);
  ASSERT_TRUE(std::isfinite(d.value) && d.sigma > 0);
  EXPECT_NEAR(d.value, t->square_pixel_encoder_divider.value, 5 * d.sigma + 1e-3);
  EXPECT_NE(html.find("Set the encoder divider to <b>" + std::to_string(t->encoder_divider) + "</b>"), std::string::npos);
}

std::string chromium_binary() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (std::ifstream(p).good()) return p;
  return {};
}

TEST(Report, RendersInHeadlessChromium) {
  const std::string chromium = chromium_binary();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (Debian package 'chromium', listed in .ci/packages.txt)";
  const auto sim = testing::simulated_session_result(true);
  testing::TempDir tmp;
  const auto html = tmp.path() / "report.html";
  const auto png = tmp.path() / "report.png";
  std::ofstream(html) << render_report_html(sim.result, sim.poses);
  const std::string cmd = "timeout 120 " + chromium +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                          " --disable-background-networking --disable-component-update --disable-sync"
                          " --user-data-dir=" + (tmp.path() / "profile").string() +
                          " --screenshot=" + png.string() + " --window-size=1200,2000 file://" + html.string() +
                          " > " + (tmp.path() / "chromium.log").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << cmd << "\n" << testing::read_file(tmp.path() / "chromium.log");
  const cv::Mat shot = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty()) << "no screenshot: " << testing::read_file(tmp.path() / "chromium.log");
  EXPECT_EQ(shot.cols, 1200);
  cv::Mat gray, ink;
  cv::cvtColor(shot, gray, cv::COLOR_BGR2GRAY);
  cv::compare(gray, 235, ink, cv::CMP_LT);
  const double ink_fraction = cv::countNonZero(ink) / static_cast<double>(ink.total());
  EXPECT_GT(ink_fraction, 0.02) << "the screenshot is (nearly) blank";
  // The plots are drawn: the blue of accepted bars and points is on the page.
  cv::Mat blue;
  cv::inRange(shot, cv::Scalar(150, 90, 10), cv::Scalar(210, 150, 60), blue);  // BGR of #1f77b4
  EXPECT_GT(cv::countNonZero(blue), 500);
  if (const char* keep = std::getenv("LSCAL_KEEP_REPORT_SCREENSHOT")) cv::imwrite(keep, shot);
}

}  // namespace
}  // namespace lscal
