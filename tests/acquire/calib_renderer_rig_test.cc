// The simulated rig with the calibration core's renderer: a stereo capture delivers exactly the
// images lscal/calib/simulate/render.h draws for the operator's poses (same seeds), in the configured sizes.
#include <gtest/gtest.h>

#include "lscal/acquire/calib_scene_renderer.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/stereo_capture.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

using testing::identical;

TEST(CalibRendererRig, StereoPairsAreTheRenderedViewsOfEachPose) {
  const SimulatedRig rig = paper_rig();
  RenderOptions o;
  o.seed = 7;
  auto renderer = std::make_shared<CalibSceneRenderer>(rig, o);
  BackendContext ctx;
  ctx.renderer = renderer;
  const std::vector<Rigid3d> poses = paper_poses(rig.pattern, {1, 2, 3});
  ctx.scene_operator = std::make_shared<SimulatedOperator>(poses);
  ctx.gpio = std::make_shared<InMemoryGpioChip>();
  auto line = make_line_scan_camera(testing::spec("line_camera", "simulated"), ctx);
  auto frame = make_frame_camera(testing::spec("frame_camera", "simulated"), ctx);
  auto trigger = make_trigger_output(testing::spec("trigger", "in_memory"), ctx);
  ASSERT_TRUE(line && frame && trigger);
  LineScanConfig lc;
  lc.width = rig.line_camera.intrinsics.sensor_pixels;
  lc.lines_per_capture = 8;
  lc.trigger = TriggerSource::kLine0;
  FrameCameraConfig fc;
  fc.width = rig.frame_camera.width;
  fc.height = rig.frame_camera.height;
  fc.external_trigger = true;
  ASSERT_TRUE((*trigger)->open());
  ASSERT_TRUE((*line)->open() && (*line)->configure(lc) && (*line)->start());
  ASSERT_TRUE((*frame)->open() && (*frame)->configure(fc) && (*frame)->start());
  StereoCaptureOptions so;
  so.line_timeout = std::chrono::milliseconds(20000);  // rendering a frame takes a while under ASan
  so.frame_timeout = std::chrono::milliseconds(20000);
  StereoCapture stereo(**line, **frame, trigger->get(), so);
  for (size_t k = 0; k < poses.size(); ++k) {
    auto pair = stereo.capture();
    ASSERT_TRUE(pair) << pair.error().message;
    RenderOptions ok = o;
    ok.seed = o.seed + k;
    auto want_line = render_line_capture(rig.line_camera, rig.pattern, poses[k], 8, ok);
    auto want_frame = render_frame(rig.frame_camera, rig.pattern, poses[k], ok);
    ASSERT_TRUE(want_line && want_frame);
    EXPECT_TRUE(identical(pair->line.image, want_line->image)) << "pose " << k + 1;
    EXPECT_TRUE(identical(pair->frame.image, want_frame->image)) << "pose " << k + 1;
    ctx.scene_operator->advance();
  }
}

}  // namespace
}  // namespace lscal::acquire
