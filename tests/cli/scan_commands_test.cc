// `lscal render --scan`, `lscal calibrate-motion` and `lscal rectify` as a user runs them: one small
// rendered scan directory (600 x 800, 6 frames) shared by the whole file; the motion against the
// truth in scan.json, the rectified image and its sigma map, and bad directories and fields refused
// with the file, the field and the fix.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lscal/calib/session/scan_plane.h"
#include "lscal/calib/session/session.h"
#include "support/test_support.h"

namespace lscal {
namespace {

std::pair<int, std::string> run_cli(const std::string& args) { return testing::run_command(std::string(LSCAL_CLI_PATH) + " " + args); }

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A directory of this process: ctest runs each test in its own process, in parallel.
std::string temp_dir(const std::string& name) { return ::testing::TempDir() + "/" + name + "." + std::to_string(::getpid()); }

// The shared scan directory, rendered once per process.
const std::string& scan_dir() {
  static const std::string dir = [] {
    const std::string d = temp_dir("lscal_scan_cli");
    std::filesystem::remove_all(d);
    auto [code, out] = run_cli("render --scan --target chessboard --scene small --out " + d);
    EXPECT_EQ(code, 0) << out;
    return d;
  }();
  return dir;
}

// The plane file's V against the truth of a rendered scan (default: the shared one), within 5 of its sigma.
void expect_velocity_of_the_rendered_scan(const std::string& plane, const std::string& dir = scan_dir()) {
  auto p = load_scan_plane(plane);
  ASSERT_TRUE(p.has_value()) << p.error().message;
  const auto truth = nlohmann::json::parse(slurp(dir + "/scan.json"))["truth"];
  for (int i = 0; i < 3; ++i) {
    const double v = truth["velocity_m_per_line"][i].get<double>();
    EXPECT_LT(std::abs(p->geometry.velocity[i] - v), 5 * std::sqrt(p->covariance(i, i)) + 1e-12) << "V " << i;
  }
}

// A copy of the shared directory to break.
std::string copy_of_scan(const std::string& name) {
  const std::string d = temp_dir(name);
  std::filesystem::remove_all(d);
  std::filesystem::copy(scan_dir(), d, std::filesystem::copy_options::recursive);
  return d;
}

TEST(ScanCommands, RenderWritesADocumentedScanDirectory) {
  const std::string& d = scan_dir();
  for (const char* f : {"scan.png", "scan.json", "rig.yaml", "frames/line_000050.png", "frames/line_000550.png"})
    EXPECT_TRUE(std::filesystem::exists(d + "/" + f)) << f;
  const auto j = nlohmann::json::parse(slurp(d + "/scan.json"));
  EXPECT_EQ(j["format"], "lscal-scan");
  EXPECT_EQ(j["scan"]["lines"], 600);
  EXPECT_EQ(j["triggers"].size(), 6u);
  EXPECT_EQ(j["truth"]["corners"].size(), 54u);
  const cv::Mat scan = cv::imread(d + "/scan.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(scan.rows, 600);
  EXPECT_EQ(scan.cols, 800);
  EXPECT_EQ(scan.depth(), CV_16U);
}

// lscal's triangle pattern: a small rendered scan (its 2n edges in every row, its markers in the
// frames) through calibrate-motion, V against the truth.
TEST(ScanCommands, CalibrateMotionReadsAPatternScan) {
  const std::string d = temp_dir("lscal_pattern_scan_cli");
  std::filesystem::remove_all(d);
  auto [c0, o0] = run_cli("render --scan --target pattern --scene small --out " + d);
  ASSERT_EQ(c0, 0) << o0;
  EXPECT_TRUE(std::filesystem::exists(d + "/pattern.yaml"));
  auto [code, out] = run_cli("calibrate-motion " + d + " --rig " + d + "/rig.yaml --out " + d + "/plane.yaml");
  ASSERT_EQ(code, 0) << out;
  for (const char* s : {"pattern edges in", "6 frames", "noise estimated from the joint fit's residuals: scan edges", "joint: ok",
                        "residuals: scan edges"})
    EXPECT_NE(out.find(s), std::string::npos) << s << "\n" << out;
  expect_velocity_of_the_rendered_scan(d + "/plane.yaml", d);
  std::filesystem::remove_all(d);
}

TEST(ScanCommands, CalibrateMotionAndRectifyAgreeWithTheTruth) {
  const std::string& d = scan_dir();
  const std::string plane = d + "/plane.yaml";
  const std::string report = d + "/motion.html";
  auto [code, out] = run_cli("calibrate-motion " + d + " --rig " + d + "/rig.yaml --out " + plane + " --report " + report);
  ASSERT_EQ(code, 0) << out;
  const std::string html = slurp(report);
  for (const char* s : {"<h2>Motion: ", "data-quantity='V_x'", "data-quantity='along_track'", "data-quantity='line_rate'",
                        "<th>frames only</th>", "plane.yaml</code>"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  for (const char* s : {"noise estimated from the joint fit's residuals", "frames-only: ok", "joint: ok", "along-track pixel on the target",
                        "line rate for square pixels", "shear"})
    EXPECT_NE(out.find(s), std::string::npos) << s << "\n" << out;
  expect_velocity_of_the_rendered_scan(plane);
  const std::string metric = d + "/metric.png", sigma = d + "/sigma.tiff";
  auto [c2, o2] = run_cli("rectify " + d + "/scan.png --rig " + d + "/rig.yaml --plane " + plane + " --pixel 0.1 --out " + metric +
                          " --sigma-map " + sigma + " --region -15,-15,95,65");
  ASSERT_EQ(c2, 0) << o2;
  const cv::Mat m = cv::imread(metric, cv::IMREAD_UNCHANGED), s = cv::imread(sigma, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(m.cols, 1101);
  ASSERT_EQ(m.rows, 801);
  ASSERT_EQ(s.type(), CV_32F);
  ASSERT_EQ(s.size(), m.size());
  // The board's centre is in the scan: a finite, small sigma (a few micrometres).
  const float centre = s.at<float>(150 + 250, 150 + 400);
  EXPECT_TRUE(std::isfinite(centre) && centre > 0 && centre < 0.05) << centre;
}

// The shared scan as a rig records it into a session (scans/s001: chunks of 128 lines, the frames
// with their trigger lines): calibrate-motion SESSION finds it and the session's rig file, and the
// motion agrees with the truth as from the scan directory; rectify reads the chunks.
TEST(ScanCommands, CalibrateMotionReadsTheScansOfASession) {
  const std::string& d = scan_dir();
  const std::string session = temp_dir("lscal_scan_session");
  std::filesystem::remove_all(session);
  {
    auto rig = load_rig_file(d + "/rig.yaml");
    ASSERT_TRUE(rig.has_value()) << rig.error().message;
    auto src = load_scan_directory(d);
    ASSERT_TRUE(src.has_value()) << src.error().message;
    auto w = SessionWriter::create(session, {}, *rig, Pattern::paper_simulation());
    ASSERT_TRUE(w.has_value()) << w.error().message;
    auto scan = w->begin_scan("s001", *src);
    ASSERT_TRUE(scan.has_value()) << scan.error().message;
    const cv::Mat image = cv::imread(d + "/scan.png", cv::IMREAD_UNCHANGED);
    for (const ScanTrigger& t : src->triggers) ASSERT_TRUE(scan->add_frame(t.line, cv::imread(src->path(t.frame), cv::IMREAD_UNCHANGED)));
    for (int first = 0; first < image.rows; first += 128)
      ASSERT_TRUE(scan->add_chunk(first, image.rowRange(first, std::min(image.rows, first + 128))));
    ASSERT_TRUE(scan->finish("complete"));
  }
  const std::string plane = session + "/plane.yaml";
  auto [code, out] = run_cli("calibrate-motion " + session + " --out " + plane);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("scans/s001: 600 lines (5 chunks, 0 lost), 6 frames, recording complete"), std::string::npos) << out;
  EXPECT_NE(out.find("joint: ok"), std::string::npos) << out;
  expect_velocity_of_the_rendered_scan(plane);
  auto [c2, o2] = run_cli("rectify " + session + "/scans/s001 --rig " + session + "/rig.yaml --plane " + plane +
                          " --pixel 0.2 --out " + session + "/metric.png --region -15,-15,95,65");
  ASSERT_EQ(c2, 0) << o2;
  EXPECT_EQ(cv::imread(session + "/metric.png", cv::IMREAD_UNCHANGED).cols, 551);
  auto [c3, o3] = run_cli("calibrate-motion " + session + " --scan s002");
  EXPECT_EQ(c3, 2) << o3;
  EXPECT_NE(o3.find("no scan 's002' in scans/"), std::string::npos) << o3;
}

TEST(ScanCommands, BadScanDirectoriesAreRefusedWithTheFileFieldAndFix) {
  const std::string rig = scan_dir() + "/rig.yaml";
  {
    auto [code, out] = run_cli("calibrate-motion /nonexistent/scan --rig " + rig);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("not a directory"), std::string::npos) << out;
    EXPECT_NE(out.find("lscal render --scan"), std::string::npos) << out;
  }
  {
    // The rendered rig holds the truth, without a covariance: nothing to propagate.
    auto [code, out] = run_cli("calibrate-motion " + scan_dir() + " --rig " + rig + " --static-uncertainty");
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("covariance: missing, so --static-uncertainty has nothing to add"), std::string::npos) << out;
  }
  {
    const std::string d = copy_of_scan("lscal_scan_missing_frame");
    std::filesystem::remove(d + "/frames/line_000250.png");
    auto [code, out] = run_cli("calibrate-motion " + d + " --rig " + rig);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("triggers[2].frame: 'frames/line_000250.png' does not exist"), std::string::npos) << out;
  }
  {
    const std::string d = copy_of_scan("lscal_scan_bad_field");
    auto j = nlohmann::json::parse(slurp(d + "/scan.json"));
    j["scan"].erase("lines");
    j["line_clock"]["kind"] = "sundial";
    std::ofstream(d + "/scan.json") << j.dump();
    auto [code, out] = run_cli("calibrate-motion " + d + " --rig " + rig);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("scan.json: scan.lines"), std::string::npos) << out;
    j["scan"]["lines"] = 600;
    std::ofstream(d + "/scan.json") << j.dump();
    auto [c2, o2] = run_cli("calibrate-motion " + d + " --rig " + rig);
    EXPECT_EQ(c2, 2) << o2;
    EXPECT_NE(o2.find("line_clock.kind: is 'sundial', must be time or encoder"), std::string::npos) << o2;
    j["line_clock"]["kind"] = "time";
    j["triggers"][3]["line"] = 100;  // out of order
    std::ofstream(d + "/scan.json") << j.dump();
    auto [c3, o3] = run_cli("calibrate-motion " + d + " --rig " + rig);
    EXPECT_EQ(c3, 2) << o3;
    EXPECT_NE(o3.find("triggers[3].line: triggers must be in increasing line order"), std::string::npos) << o3;
  }
  {
    // A blank scan: no corners to find.
    const std::string d = copy_of_scan("lscal_scan_blank");
    cv::imwrite(d + "/scan.png", cv::Mat(600, 800, CV_16U, cv::Scalar(30000)));
    auto [code, out] = run_cli("calibrate-motion " + d + " --rig " + rig);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("/scan.png: scan: chessboard of 9 x 6 inner corners not found"), std::string::npos) << out;
    EXPECT_NE(out.find("too few corners"), std::string::npos) << out;
  }
  {
    auto [code, out] = run_cli("rectify " + scan_dir() + "/scan.png --rig " + rig + " --plane " + rig + " --pixel 0.1 --out /tmp/x.png");
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("rig.yaml: format: is 'lscal-rig', must be 'lscal-scan-plane' (lscal calibrate-motion --out writes one)"),
              std::string::npos) << out;
  }
}

}  // namespace
}  // namespace lscal
