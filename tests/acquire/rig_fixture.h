// A simulated rig built through the factory, as the daemon would build it from its config.
#pragma once

#include <memory>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scene_renderer.h"
#include "test_renderer.h"

namespace lscal::acquire::testing {

// Same size, type and every pixel.
inline bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

inline BackendSpec spec(const std::string& role, const std::string& backend,
                        std::map<std::string, std::string> settings = {}) {
  return {role, backend, Settings(role + " (" + backend + ")", std::move(settings))};
}

struct SimRig {
  static constexpr int kLineWidth = 256;
  static constexpr int kFrameWidth = 32;
  static constexpr int kFrameHeight = 24;

  explicit SimRig(int poses = 5) {
    renderer = std::make_shared<CodedRenderer>(kLineWidth, kFrameWidth, kFrameHeight);
    context.renderer = renderer;
    context.scene_operator = std::make_shared<SimulatedOperator>(coded_poses(poses));
    context.gpio = std::make_shared<InMemoryGpioChip>();
  }

  std::unique_ptr<LineScanCameraDevice> line_camera(std::map<std::string, std::string> settings = {}) {
    auto c = make_line_scan_camera(spec("line_camera", "simulated", std::move(settings)), context);
    EXPECT_TRUE(c) << (c ? "" : c.error().message);
    return c ? std::move(*c) : nullptr;
  }
  std::unique_ptr<FrameCameraDevice> frame_camera(std::map<std::string, std::string> settings = {}) {
    auto c = make_frame_camera(spec("frame_camera", "simulated", std::move(settings)), context);
    EXPECT_TRUE(c) << (c ? "" : c.error().message);
    return c ? std::move(*c) : nullptr;
  }
  std::unique_ptr<TriggerOutput> trigger_output() {
    auto t = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "200"}}), context);
    EXPECT_TRUE(t);
    return t ? std::move(*t) : nullptr;
  }

  static LineScanConfig line_config(TriggerSource trigger, int lines = 4) {
    LineScanConfig c;
    c.width = kLineWidth;
    c.lines_per_capture = lines;
    c.trigger = trigger;
    return c;
  }
  static FrameCameraConfig frame_config(bool external_trigger, double rate = 50.0) {
    FrameCameraConfig c;
    c.width = kFrameWidth;
    c.height = kFrameHeight;
    c.external_trigger = external_trigger;
    c.frame_rate_hz = rate;
    return c;
  }

  std::shared_ptr<CodedRenderer> renderer;
  BackendContext context;
};

// Checks every pixel of a capture against the coded renderer's line profile for `pose_code`.
inline ::testing::AssertionResult is_line_profile(const cv::Mat& img, int pose_code, int lines) {
  if (img.rows != lines || img.cols != SimRig::kLineWidth || img.type() != CV_8UC1)
    return ::testing::AssertionFailure() << "shape " << img.cols << "x" << img.rows << " type " << img.type();
  for (int r = 0; r < img.rows; ++r)
    for (int v = 0; v < img.cols; ++v)
      if (img.at<uint8_t>(r, v) != CodedRenderer::line_pixel(pose_code, v))
        return ::testing::AssertionFailure() << "pixel (" << r << "," << v << ") differs";
  return ::testing::AssertionSuccess();
}

}  // namespace lscal::acquire::testing
