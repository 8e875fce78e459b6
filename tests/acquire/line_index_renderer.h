// A scene whose every line says which line it is: line n of a stream (capture k of `lines` lines
// holds lines (k - 1) * lines ..) carries n in its first three pixels (little endian, 8-bit), and
// the k-th frame is filled with k % 256. Cheap (no rendering), for tests that count lines and
// frames rather than measure them: the scan recorder's streaming-frame test and the qemu guest's.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "lscal/acquire/scene_renderer.h"

namespace lscal::testing {

class LineIndexRenderer final : public acquire::SceneRenderer {
 public:
  LineIndexRenderer(int width, int frame_width, int frame_height) : width_(width), frame_width_(frame_width), frame_height_(frame_height) {}

  Expected<cv::Mat> render_line(const Rigid3d&, int lines) override { return cv::Mat(lines, width_, CV_8UC1, cv::Scalar(0)); }
  Expected<cv::Mat> render_frame(const Rigid3d&) override { return cv::Mat(frame_height_, frame_width_, CV_8UC1, cv::Scalar(0)); }
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override {
    cv::Mat out(lines, width_, CV_8UC1, cv::Scalar(0));
    for (int r = 0; r < lines; ++r) {
      const uint64_t n = (sequence - 1) * static_cast<uint64_t>(lines) + static_cast<uint64_t>(r);
      for (int b = 0; b < 3; ++b) out.at<uint8_t>(r, b) = static_cast<uint8_t>(n >> (8 * b));
    }
    return Expected<cv::Mat>(std::move(out));
  }
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override {
    return Expected<cv::Mat>(cv::Mat(frame_height_, frame_width_, CV_8UC1, cv::Scalar(static_cast<double>(trigger_sequence % 256))));
  }

  // The line number a line of this scene carries.
  static int64_t line_of(const cv::Mat& row) {
    return row.at<uint8_t>(0, 0) | (row.at<uint8_t>(0, 1) << 8) | (row.at<uint8_t>(0, 2) << 16);
  }

 private:
  const int width_, frame_width_, frame_height_;
};

}  // namespace lscal::testing
