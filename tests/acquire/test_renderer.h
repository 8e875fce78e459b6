// A small test-only SceneRenderer: the image encodes the pose, so a test can tell which pose a
// simulated camera rendered, and every pixel value is known exactly.
#pragma once

#include <atomic>
#include <cmath>

#include "lscal/acquire/scene_renderer.h"

namespace lscal::acquire::testing {

class CodedRenderer : public SceneRenderer {
 public:
  CodedRenderer(int line_width, int frame_width, int frame_height)
      : line_width_(line_width), frame_width_(frame_width), frame_height_(frame_height) {}

  // The pose's code: millimetres of translation along z.
  static int code(const Rigid3d& pose) { return static_cast<int>(std::lround(pose.translation.z() * 1000.0)); }
  static uint8_t line_pixel(int code, int v) { return static_cast<uint8_t>(16 + (v * 7 + code) % 224); }
  static uint8_t frame_pixel(int code, int row, int col) { return static_cast<uint8_t>((row + 3 * col + code) % 251); }

  Expected<cv::Mat> render_line(const Rigid3d& pose, int lines) override {
    ++line_renders;
    cv::Mat m(lines, line_width_, CV_8UC1);
    const int c = code(pose);
    for (int r = 0; r < lines; ++r)
      for (int v = 0; v < line_width_; ++v) m.at<uint8_t>(r, v) = line_pixel(c, v);
    return m;
  }
  Expected<cv::Mat> render_frame(const Rigid3d& pose) override {
    ++frame_renders;
    cv::Mat m(frame_height_, frame_width_, CV_8UC1);
    const int c = code(pose);
    for (int r = 0; r < frame_height_; ++r)
      for (int col = 0; col < frame_width_; ++col) m.at<uint8_t>(r, col) = frame_pixel(c, r, col);
    return m;
  }

  std::atomic<int> line_renders{0};
  std::atomic<int> frame_renders{0};

 private:
  int line_width_, frame_width_, frame_height_;
};

// Poses 500 mm, 510 mm, ... in front of the frame camera.
inline std::vector<Rigid3d> coded_poses(int n) {
  std::vector<Rigid3d> poses;
  for (int i = 0; i < n; ++i) poses.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5 + 0.01 * i));
  return poses;
}

}  // namespace lscal::acquire::testing
