// refine_scan_corners (measure/scan_measurement.h) on its own, against the truth of the shared
// noise-free 600 x 800 rendered scan (scan_fixture.h): from starts a pixel off it converges to the
// true corners with no pixel-phase bias, and a corner it cannot refine is kept as given.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lscal/calib/measure/scan_measurement.h"
#include "lscal/calib/simulate/render_scan.h"
#include "scan_fixture.h"

namespace lscal {
namespace {

using testing::exact_chessboard_scan;

// The true corners, each moved by `radius` px in a direction that varies from corner to corner.
std::vector<Eigen::Vector2d> starts_off_the_truth(const RenderedScan& scan, double radius) {
  std::vector<Eigen::Vector2d> uv;
  for (const ScanCornerTruth& c : scan.corners) {
    const double a = 2.4 * c.id;
    uv.push_back(c.scan + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return uv;
}

// The smallest spacing of neighbouring true corners along u or v (what detect_scan_chessboard passes).
double corner_spacing(const RenderedScan& scan, const ChessboardTarget& b) {
  double spacing = 1e9;
  std::vector<Eigen::Vector2d> uv(static_cast<size_t>(b.inner_cols * b.inner_rows));
  for (const ScanCornerTruth& c : scan.corners) uv[static_cast<size_t>(c.id)] = c.scan;
  for (int r = 0; r < b.inner_rows; ++r)
    for (int c = 0; c + 1 < b.inner_cols; ++c) {
      const size_t i = static_cast<size_t>(r * b.inner_cols + c);
      spacing = std::min(spacing, (uv[i + 1] - uv[i]).cwiseAbs().maxCoeff());
      if (r + 1 < b.inner_rows) spacing = std::min(spacing, (uv[i + static_cast<size_t>(b.inner_cols)] - uv[i]).cwiseAbs().maxCoeff());
    }
  return spacing;
}

TEST(RefineScanCorners, ConvergesToTheTrueCornersFromAPixelOff) {
  const RenderedScan& scan = exact_chessboard_scan();
  const ScanScene scene = small_scan_scene(ScanTargetKind::kChessboard);
  ASSERT_EQ(scan.corners.size(), 54u);
  const double spacing = corner_spacing(scan, scene.board);
  ASSERT_GT(spacing, 20.0);
  // Error statistics of corners (u, v) against the truth; `slope`: the u error against each corner's
  // line phase (frac(u) - 0.5), where a pixel-phase bias shows.
  struct Stats {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero(), rms = Eigen::Vector2d::Zero();
    double worst = 0, slope = 0;
  };
  auto stats = [&](const std::vector<Eigen::Vector2d>& uv) {
    Stats st;
    Eigen::Vector2d ms = Eigen::Vector2d::Zero();
    double su = 0, suu = 0, sue = 0;
    for (size_t i = 0; i < uv.size(); ++i) {
      const Eigen::Vector2d e = uv[i] - scan.corners[i].scan;
      st.mean += e, ms += e.cwiseAbs2(), st.worst = std::max(st.worst, e.norm());
      const double phase = scan.corners[i].scan.x() - std::floor(scan.corners[i].scan.x()) - 0.5;
      su += phase, suu += phase * phase, sue += phase * e.x();
    }
    const double n = static_cast<double>(uv.size());
    st.mean /= n;
    st.slope = (sue - su * st.mean.x()) / (suu - su * su / n);
    st.rms = (ms / n).cwiseSqrt();
    return st;
  };
  // cornerSubPix (float, window as detect_chessboard's) from the same starts: its pixel-phase bias,
  // which the test must be able to see.
  {
    std::vector<Eigen::Vector2d> xy;
    for (const auto& q : starts_off_the_truth(scan, 0.3)) xy.emplace_back(q.y(), q.x());
    std::vector<Eigen::Vector2d> uv;
    for (const auto& q : refine_corners(scan.image, xy, 10)) uv.emplace_back(q.y(), q.x());
    const Stats st = stats(uv);
    std::printf("cornerSubPix: RMS (u %.5f, v %.5f) px, u error vs line phase %.5f px/line\n", st.rms.x(), st.rms.y(), st.slope);
  }
  for (double radius : {0.3, 1.0}) {
    const auto start = starts_off_the_truth(scan, radius);
    const auto refined = refine_scan_corners(scan.image, start, spacing);
    ASSERT_EQ(refined.size(), start.size());
    const Stats st = stats(refined);
    const Eigen::Vector2d mean = st.mean, rms = st.rms;
    const double worst = st.worst, slope = st.slope;
    std::printf("start %.1f px off: mean (%.5f, %.5f) RMS (u %.5f, v %.5f) max %.5f px, u error vs line phase %.5f px/line\n", radius,
                mean.x(), mean.y(), rms.x(), rms.y(), worst, slope);
    // Measured noise-free: RMS about 0.0004 px from either start (the detector's own figure).
    EXPECT_LT(rms.maxCoeff(), 0.002) << radius;
    EXPECT_LT(worst, 0.005) << radius;
    EXPECT_LT(mean.norm(), 0.001) << radius;
    // cornerSubPix from the same starts: a slope of -0.12 px per line of phase here (measured); this one has none.
    EXPECT_LT(std::abs(slope), 0.003) << radius;
  }
}

TEST(RefineScanCorners, KeepsACornerItCannotRefine) {
  const RenderedScan& scan = exact_chessboard_scan();
  const ScanScene scene = small_scan_scene(ScanTargetKind::kChessboard);
  const double spacing = corner_spacing(scan, scene.board);
  // Corner 20's neighbourhood painted flat: no edge to find there.
  cv::Mat flat = scan.image.clone();
  const Eigen::Vector2d c20 = scan.corners.at(20).scan;
  const int h = static_cast<int>(0.4 * spacing);
  flat(cv::Rect(static_cast<int>(c20.y()) - h, static_cast<int>(c20.x()) - h, 2 * h, 2 * h)).setTo(cv::Scalar(30000));
  std::vector<Eigen::Vector2d> start = starts_off_the_truth(scan, 0.5);
  // And a start at the image border, where the windows leave the scan.
  start.push_back(Eigen::Vector2d(2.0, 2.0));
  const auto refined = refine_scan_corners(flat, start, spacing);
  ASSERT_EQ(refined.size(), start.size());
  EXPECT_EQ(refined[20], start[20]);
  EXPECT_EQ(refined.back(), start.back());
  // The others are refined as usual (corner 20's neighbours' edges still reach into their own squares).
  int refined_well = 0;
  for (size_t i = 0; i < scan.corners.size(); ++i)
    if (i != 20 && (refined[i] - scan.corners[i].scan).norm() < 0.005) ++refined_well;
  EXPECT_GE(refined_well, 49);
}

}  // namespace
}  // namespace lscal
