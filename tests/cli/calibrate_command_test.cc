// `lscal calibrate` end to end on sessions whose detections are in the session cache (simulated
// detections of the paper's rig; the images are placeholders of the right size). Replay sessions
// with rendered images, measured by the real detectors, are in replay_test.cc.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli/cli_support.h"
#include "lscal/calib/estimate/view_plane_accuracy.h"
#include "lscal/calib/session/pose_measurement.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/session.h"
#include "lscal/calib/simulate/render_scan.h"
#include "support/session_support.h"

namespace lscal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct LscalRun {
  int exit_code = -1;
  std::string out;
};

// cli_support.h's run_lscal, by field name.
LscalRun lscal_run(const std::string& arguments) {
  auto [exit_code, out] = testing::run_lscal(arguments);
  return {exit_code, std::move(out)};
}

// A session of the paper's rig with poses M1..M8 whose detections are cached; `bad_pose` >= 0
// shifts that pose's edges by 1.5 px (the pattern moved between the exposures).
fs::path write_cached_session(const fs::path& dir, int bad_pose) {
  const SimulatedRig rig = paper_rig();
  return testing::write_cached_session(dir, rig, testing::rig_file_of(rig, "paper-rig"), {1, 2, 3, 4, 5, 6, 7, 8}, 7, bad_pose);
}

TEST(CalibrateCommand, CalibratesRejectsTheBadPoseAndWritesAllOutputs) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", 3);
  const LscalRun r = lscal_run("calibrate " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("8 detections from the cache, 0 measured"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rejected M4 (residual)"), std::string::npos) << r.out;
  const json j = json::parse(testing::read_file(dir / "result.json"));
  ASSERT_EQ(j.at("rejected_views").size(), 1u);
  EXPECT_EQ(j.at("rejected_views")[0].at("id"), "M4");
  EXPECT_TRUE(j.at("quality").at("passed").get<bool>());
  const SimulatedRig rig = paper_rig();
  EXPECT_NEAR(j.at("line_camera").at("f").get<double>(), rig.line_camera.intrinsics.f, 60.0);
  EXPECT_NEAR(j.at("line_camera").at("v0").get<double>(), rig.line_camera.intrinsics.v0, 30.0);
  const std::string report = testing::read_file(dir / "report.html");
  EXPECT_NE(report.find("M4 (rejected)"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "result.yaml"));
  // No temporary file is left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(CalibrateCommand, ReRunWithOtherOptionsUsesTheCache) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  const auto stamp = fs::last_write_time(dir / "cache" / "M1.detections.json");
  // The paper's estimator always estimates k, which this geometry does not determine (method.md):
  // sigma(v0) exceeds the quality limit, so the run is a quality failure (3), results written.
  const LscalRun a = lscal_run("calibrate " + dir.string() + " --estimator paper");
  ASSERT_EQ(a.exit_code, 3) << a.out;
  EXPECT_NE(a.out.find("Distortion not observable: k ="), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("0 measured"), std::string::npos) << a.out;
  EXPECT_NE(json::parse(testing::read_file(dir / "result.json")).at("estimator").get<std::string>().find("paper"), std::string::npos);
  const LscalRun b = lscal_run("calibrate " + dir.string() + " --estimator mle --alpha 1e-3");
  ASSERT_EQ(b.exit_code, 0) << b.out;
  EXPECT_NE(b.out.find("0 measured"), std::string::npos) << b.out;
  EXPECT_EQ(fs::last_write_time(dir / "cache" / "M1.detections.json"), stamp);
}

TEST(CalibrateCommand, AdvisePrintsTheNextPose) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  const LscalRun r = lscal_run("calibrate " + dir.string() + " --advise --target-f-rel 1e-6 --target-v0 0.001");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("guidance: Predicted now"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Next pose: Hold the pattern"), std::string::npos) << r.out;
  const json g = json::parse(testing::read_file(dir / "result.json")).at("guidance");
  EXPECT_FALSE(g.at("enough").get<bool>());
  EXPECT_LT(g.at("next").at("predicted_sigma_f_px").get<double>(), g.at("sigma_f_px").get<double>());
}

// The user's accuracy in mm (--target-mm; the rig file's `accuracy` by default): the result says
// how close each part of the sensor came, and the guidance advises towards it.
TEST(CalibrateCommand, MillimetreTargetIsReportedAlongTheSensorAndGuides) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  const LscalRun r = lscal_run("calibrate " + dir.string() + " --advise --target-mm 0.001 --working-distance 0.8");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("accuracy: Accuracy target NOT met"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("high-v end"), std::string::npos) << r.out;
  const json result = json::parse(testing::read_file(dir / "result.json"));
  const json& a = result.at("accuracy");
  EXPECT_DOUBLE_EQ(a.at("working_distance_m").get<double>(), 0.8);
  const json& points = a.at("position_error").at("points");
  ASSERT_EQ(points.size(), static_cast<size_t>(kProfileSamples));
  double worst = 0;
  int within = 0;
  for (const json& p : points) {
    const double radius = p.at("radius_mm").get<double>();
    EXPECT_NEAR(radius, std::hypot(p.at("along_mm").get<double>(), p.at("across_mm").get<double>()), 1e-12);
    worst = std::max(worst, radius);
    within += radius <= 0.001;
  }
  EXPECT_DOUBLE_EQ(a.at("position_error").at("worst_mm").get<double>(), worst);
  EXPECT_EQ(a.at("within").get<int>(), within);
  EXPECT_FALSE(a.at("met").get<bool>());
  const json& g = result.at("guidance");
  EXPECT_FALSE(g.at("enough").get<bool>());
  ASSERT_TRUE(g.contains("position_error"));
  EXPECT_LT(g.at("next").at("predicted_position_mm").get<double>(), g.at("position_error").at("worst_mm").get<double>());
  EXPECT_NE(g.at("summary").get<std::string>().find("sensor positions within it"), std::string::npos);
  EXPECT_EQ(lscal_run("calibrate " + dir.string() + " --target-mm -1").exit_code, 2);
}

TEST(CalibrateCommand, ExitCodesForBadInputAndFailedQuality) {
  testing::TempDir tmp;
  EXPECT_EQ(lscal_run("calibrate " + (tmp.path() / "nope").string()).exit_code, 2);
  EXPECT_EQ(lscal_run("calibrate").exit_code, 2);
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  EXPECT_EQ(lscal_run("calibrate " + dir.string() + " --estimator banana").exit_code, 2);
  EXPECT_EQ(lscal_run("calibrate " + dir.string() + " --frobnicate").exit_code, 2);
  const LscalRun q = lscal_run("calibrate " + dir.string() + " --max-sigma-v0 1e-6");
  EXPECT_EQ(q.exit_code, 3) << q.out;
  EXPECT_NE(q.out.find("quality check failed: v0_determined"), std::string::npos) << q.out;
  EXPECT_FALSE(json::parse(testing::read_file(dir / "result.json")).at("quality").at("passed").get<bool>());
  std::ofstream(dir / "session.json") << "{ broken";
  const LscalRun bad = lscal_run("calibrate " + dir.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("session.json"), std::string::npos) << bad.out;
}

// --update-rig / --rig-out: the calibration reaches a rig file only when it passed its quality
// checks (update_rig_file(), shared with lscald), atomically, keeping the rest of the file.
TEST(CalibrateCommand, UpdateRigOnlyWhenQualityPasses) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  const std::string before = testing::read_file(dir / "rig.yaml");
  const LscalRun failed = lscal_run("calibrate " + dir.string() + " --quiet --update-rig --max-sigma-v0 1e-6");
  EXPECT_EQ(failed.exit_code, 3) << failed.out;
  EXPECT_NE(failed.out.find("rig file not updated: the result failed its quality checks"), std::string::npos) << failed.out;
  EXPECT_EQ(testing::read_file(dir / "rig.yaml"), before);

  const LscalRun ok = lscal_run("calibrate " + dir.string() + " --quiet --update-rig");
  ASSERT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_NE(ok.out.find("rig file " + (dir / "rig.yaml").string() + " updated"), std::string::npos) << ok.out;
  auto rig = load_rig_file((dir / "rig.yaml").string());
  ASSERT_TRUE(rig) << rig.error().message;
  ASSERT_TRUE(rig->calibration.has_value());
  const json r = json::parse(testing::read_file(dir / "result.json"));
  EXPECT_NEAR(rig->calibration->camera.intrinsics.f, r.at("line_camera").at("f").get<double>(), 1e-6);
  EXPECT_EQ(rig->calibration->session, "session");
  EXPECT_TRUE(load_session(dir)) << "the session still loads with its updated rig file";

  // Into another file: new (the session's rig plus the calibration), or an existing one of the same rig.
  const fs::path out = tmp.path() / "bench-rig.yaml";
  ASSERT_EQ(lscal_run("calibrate " + dir.string() + " --quiet --rig-out " + out.string()).exit_code, 0);
  auto created = load_rig_file(out.string());
  ASSERT_TRUE(created) << created.error().message;
  EXPECT_TRUE(created->calibration.has_value());
  RigFile mine = *created;
  mine.calibration.reset();
  mine.line_pixel_pitch_um = 7.0;  // something only this file knows
  ASSERT_TRUE(write_file_atomically(out, rig_to_yaml(mine)));
  ASSERT_EQ(lscal_run("calibrate " + dir.string() + " --quiet --rig-out " + out.string()).exit_code, 0);
  auto kept = load_rig_file(out.string());
  ASSERT_TRUE(kept) << kept.error().message;
  EXPECT_TRUE(kept->calibration.has_value());
  EXPECT_EQ(kept->line_pixel_pitch_um, 7.0);

  // A rig file of another rig is refused before anything is done, and left as it was.
  mine.rig_id = "other-rig";
  ASSERT_TRUE(write_file_atomically(out, rig_to_yaml(mine)));
  const std::string other = testing::read_file(out);
  const LscalRun wrong = lscal_run("calibrate " + dir.string() + " --quiet --rig-out " + out.string());
  EXPECT_EQ(wrong.exit_code, 2) << wrong.out;
  EXPECT_NE(wrong.out.find("the rig file of rig 'other-rig'"), std::string::npos) << wrong.out;
  EXPECT_EQ(testing::read_file(out), other);
  EXPECT_EQ(lscal_run("calibrate " + dir.string() + " --update-rig --rig-out " + out.string()).exit_code, 2);
}

}  // namespace
}  // namespace lscal

namespace lscal {
namespace {

// A session that also holds a recorded scan (the paper rig's scan of a moving chessboard, 600
// lines, 3 frames, rendered): lscal calibrate calibrates the poses, then the scan's motion through
// the new calibration, prints V +- sigma, the along-track pixel and the square-pixel line rate,
// and adds the scan's motion section to report.html. V against the scene's: the printed sigma is conditional on the static
// calibration (motion_calibration.h), whose own error (simulated detections of 8 poses) it does not
// include; measured here 0.6 to 5 sigma. So: within 3 sigma plus 0.1 % of |V| (the static
// calibration's share; measured 0.009 % along V_x, 0.07 % of |V| along V_z).
TEST(CalibrateCommand, IncludesTheMotionOfTheSessionsScans) {
  testing::TempDir tmp;
  const fs::path dir = write_cached_session(tmp.path() / "session", -1);
  const ScanScene scene = paper_scan_scene(ScanTargetKind::kChessboard, 600, 4e-4, 3);
  auto rendered = render_scan(scene);
  ASSERT_TRUE(rendered.has_value()) << rendered.error().message;
  {
    auto w = SessionWriter::resume(dir);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    ScanDirectory d;
    d.sensor_pixels = rendered->image.cols;
    d.significant_bits = rendered->image.depth() == CV_16U ? 16 : 8;
    d.clock = scene.clock;
    d.board = scene.board;
    auto scan = w->begin_scan("s001", d);
    ASSERT_TRUE(scan.has_value()) << scan.error().message;
    for (const auto& f : rendered->frames) ASSERT_TRUE(scan->add_frame(f.line, f.image));
    for (int first = 0; first < rendered->image.rows; first += 256)
      ASSERT_TRUE(scan->add_chunk(first, rendered->image.rowRange(first, std::min(rendered->image.rows, first + 256))));
    ASSERT_TRUE(scan->finish("complete"));
  }
  const LscalRun r = lscal_run("calibrate " + dir.string() + " --estimator mle");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto at = r.out.find("scan 's001' (600 lines, 3 frames):\nmotion (joint): V = (");
  ASSERT_NE(at, std::string::npos) << r.out;
  for (const char* s : {"along-track pixel size on the target", "line rate", "report.html: a motion section for each of 1 scans"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  // The session's report holds the scan's motion section after the static calibration: V, both pixel
  // sizes, the shear, the square-pixel line rate and where the rectified image would come from.
  EXPECT_FALSE(fs::exists(dir / "motion.html"));
  std::ifstream report_file(dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(report_file)), std::istreambuf_iterator<char>());
  const auto section = html.find("<h2>Motion: ");
  ASSERT_NE(section, std::string::npos) << "no motion section in report.html";
  EXPECT_NE(html.find("s001", section), std::string::npos);
  for (const char* q : {"V_x", "V_y", "V_z", "along_track", "across_track", "shear", "line_rate"})
    EXPECT_NE(html.find(std::string("data-quantity='") + q + "'", section), std::string::npos) << q;
  // The scan rectified onto its target plane, beside the session.
  EXPECT_NE(html.find("Rectified scan: <code>" + (dir / "rectified-s001.png").string(), section), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "rectified-s001.png"));
  EXPECT_NE(html.find("scan corners", section), std::string::npos);
  // "V = (x +- sx mm/line, y +- sy mm/line, z +- sz mm/line)"
  std::istringstream in(r.out.substr(r.out.find("V = (", at) + 5));
  for (int i = 0; i < 3; ++i) {
    double v = 0, sigma = 0;
    std::string pm, unit;
    in >> v >> pm >> sigma >> unit;
    ASSERT_EQ(pm, "+-") << r.out;
    EXPECT_LT(std::abs(v - scene.geometry.velocity[i] * 1e3), 3 * sigma + 1e-3 * scene.geometry.velocity.norm() * 1e3) << "V[" << i << "] " << v << " +- " << sigma << " truth "
                                                                          << scene.geometry.velocity[i] * 1e3;
  }
}

}  // namespace
}  // namespace lscal
