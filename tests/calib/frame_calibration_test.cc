// Zhang's calibration on rendered chessboards recovers the frame camera that rendered them.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "calib/image_test_poses.h"
#include "lscal/calib/frame_calibration.h"
#include "lscal/calib/render.h"

namespace lscal {
namespace {

TEST(FrameCalibration, RecoversIntrinsicsFromRenderedChessboards) {
  FrameCamera truth = FrameCamera::pinhole(1600, 1200, 3000, 3010, 805, 596);
  truth.params[FrameCamera::kK1] = -0.12;
  truth.params[FrameCamera::kK2] = 0.15;
  const ChessboardTarget board{9, 6, 0.04};
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<cv::Mat> images;
  std::vector<std::string> ids;
  // The board centred, turned and tilted like a hand-held target, fully in view.
  const double bw = (board.inner_cols + 1) * board.square, bh = (board.inner_rows + 1) * board.square;
  auto in_view = [&](const Rigid3d& T) {
    for (double x : {-2 * board.square, bw})
      for (double y : {-2 * board.square, bh}) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, 0);
        const Eigen::Vector2d px = truth.project(p);
        if (p.z() <= 0 || px.x() < 5 || px.y() < 5 || px.x() > truth.width - 6 || px.y() > truth.height - 6) return false;
      }
    return true;
  };
  Pattern extent;  // the pose helper centres a pattern's triangles: give it the board's size
  extent.triangle_width = bw - 2 * board.square;
  extent.triangle_height = (bh - 2 * board.square) / extent.num_triangles;
  while (images.size() < 10) {
    const Rigid3d pose = testing::pattern_pose(extent, 1.1 + 0.3 * u(rng), 0.3 * u(rng), 0.6 * std::abs(u(rng)) + 0.1,
                                               M_PI * u(rng), Eigen::Vector2d(0.1 * u(rng), 0.08 * u(rng)));
    if (!in_view(pose)) continue;
    RenderOptions o;
    o.seed = 40 + images.size();
    auto fr = render_chessboard(truth, board, pose, o);
    ASSERT_TRUE(fr.has_value()) << fr.error().message;
    images.push_back(fr->image);
    ids.push_back("board" + std::to_string(images.size()));
  }
  FrameCalibrationOptions o;
  o.target = board;
  auto r = calibrate_frame_camera(images, ids, o);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  std::printf("calibrate-frame on %zu rendered views: RMS %.3f px; fx %.2f (%.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f)\n",
              r->observations.size(), r->rms_px, r->camera.fx(), truth.fx(), r->camera.fy(), truth.fy(), r->camera.cx(),
              truth.cx(), r->camera.cy(), truth.cy());
  EXPECT_GE(r->observations.size(), 10u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r->camera.params[i], truth.params[i], 0.5) << "parameter " << i;
  EXPECT_NEAR(r->camera.params[FrameCamera::kK1], truth.params[FrameCamera::kK1], 0.01);
  for (int i = 0; i < 4; ++i) EXPECT_GT(r->stddev[i], 0.0);
  EXPECT_LT(r->rms_px, 0.3);

  // The YAML the command writes reads back to the same camera.
  auto back = parse_frame_camera_yaml(frame_camera_to_yaml(r->camera, &*r), "test.yaml");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  for (int i = 0; i < FrameCamera::kNumParams; ++i) EXPECT_NEAR(back->params[i], r->camera.params[i], 1e-9 * (1 + std::abs(r->camera.params[i])));
}

TEST(FrameCalibration, TooFewBoardsAndBadYaml) {
  std::vector<cv::Mat> images(3, cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  auto r = calibrate_frame_camera(images, {"a", "b", "c"});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("found in 0 image(s)"), std::string::npos) << r.error().message;
  auto y = parse_frame_camera_yaml("frame_camera: {width: 10, height: 10, fx: 1, fy: 1, cx: 0}", "rig.yaml");
  ASSERT_FALSE(y.has_value());
  EXPECT_NE(y.error().message.find("rig.yaml: frame_camera.cy: missing"), std::string::npos) << y.error().message;
  auto d = parse_frame_camera_yaml("frame_camera: {width: 10, height: 10, fx: 1, fy: 1, cx: 0, cy: 0, distortion: [1, 2, 3]}", "rig.yaml");
  ASSERT_FALSE(d.has_value());
  EXPECT_NE(d.error().message.find("distortion"), std::string::npos);
}

}  // namespace
}  // namespace lscal
