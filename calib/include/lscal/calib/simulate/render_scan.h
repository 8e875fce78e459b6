// Rendered scans of a moving target (issue 13): the line-scan camera's scan of a chessboard or of
// lscal's triangle pattern moving with constant velocity V (model/scan_model.h), and the frame
// camera's images at the trigger lines, with exact truth.
//
// Image formation is render.h's, through the same code (simulate/render_internal.h): a scan pixel
// (u, v) covers [u - 0.5, u + 0.5] lines (the line period: the exposure spans the whole period) x
// [v - 0.5, v + 0.5] pixels; its footprint on the target is the quadrilateral of the target points
// that its four corners see (scan_to_target), and it gets the exact area of that footprint covered by
// black, white and background. Then the illumination gradient (along v), the Gaussian optical blur
// (blur_sigma_px along v; along_track_blur_lines along u), vignetting along v (as a line capture),
// shot and read noise and quantisation. A row is therefore what render_line_capture renders for one
// line of the target at pose line_from_target_at(row), integrated over the line period. Rendering
// each row as a static capture at its own pose instead would point-sample along the track: an edge
// across the track would be a step of a whole line, which no detector locates to a tenth of a line.
//
// Frames: the frame camera is triggered at lines first_trigger + k * trigger_every (< lines) and
// exposes instantly at the line's centre; frame_from_target = line_from_frame.inverse() *
// line_from_target_at(line).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/calibration_targets.h"
#include "lscal/calib/model/frame_camera.h"
#include "lscal/calib/model/observations.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/model/scan_model.h"
#include "lscal/calib/session/scan_directory.h"
#include "lscal/calib/simulate/render.h"

namespace lscal {

struct ScanScene {
  ScanGeometry geometry;      // intrinsics.sensor_pixels is the scan's width (columns v)
  int lines = 600;            // the scan's height (rows u)
  LineClock clock;            // what one line is (written to the scan directory)
  FrameCamera frame_camera;
  Rigid3d line_from_frame;    // the rig's extrinsic calibration
  int trigger_every = 100;    // lines between frame triggers (0: no frames)
  int first_trigger = 50;     // the first trigger line
  ScanTargetKind target = ScanTargetKind::kChessboard;
  ChessboardTarget board;     // target == kChessboard
  Pattern pattern;            // target == kPattern

  Status check() const;
  std::vector<int> trigger_lines() const;
};

struct ScanRenderOptions {
  RenderOptions image;                // the scan's and the frames' image formation (render.h)
  double along_track_blur_lines = -1; // Gaussian blur along u in lines; < 0: image.blur_sigma_px
  bool frames = true;                 // render the frames at the triggers
  Status check() const;
};

// A chessboard corner in the scan: its id (ChessboardTarget order), target (X, Y) and exact scan
// position (u, v) = project_to_scan.
struct ScanCornerTruth {
  int id = 0;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  Eigen::Vector2d scan = Eigen::Vector2d::Zero();
};

// An edge of the pattern in one scan row: the row, feature line i (1..2n), exact v at the row's centre.
struct ScanEdgeTruth {
  int row = 0;
  int line = 0;
  double v = 0.0;
};

struct RenderedTriggerFrame {
  int line = 0;                          // the trigger line
  Rigid3d frame_from_target;
  cv::Mat image;
  std::vector<MarkerObservation> truth;  // chessboard corners (id = corner id) or pattern markers
};

struct RenderedScan {
  cv::Mat image;                          // lines x sensor_pixels, CV_8U or CV_16U
  std::vector<ScanCornerTruth> corners;   // kChessboard: the corners inside the scan
  std::vector<ScanEdgeTruth> edges;       // kPattern: every row whose cut meets all 2n feature lines
  std::vector<RenderedTriggerFrame> frames;
};

Expected<RenderedScan> render_scan(const ScanScene& scene, const ScanRenderOptions& options = {});

// The paper's rig (simulation.h: line f = 5000, v0 = 1024, 2048 px, k = 0.001; frame 1600 x 1200,
// fx = 3000; line_from_frame t = (0, -0.1 m, 0)) scanning a target about 1 m away at
// `metres_per_line` along the line X axis (with a small shear: V = |V| (0.995, 0.05, 0.087)),
// tilted 20 degrees about the line X axis and 10 degrees about Y; `triggers` frames spread
// evenly over `lines`. Chessboard: 9 x 6 inner corners of 20 mm; pattern: Pattern::paper_real().
ScanScene paper_scan_scene(ScanTargetKind kind, int lines = 2400, double metres_per_line = 1e-4, int triggers = 12);
// The same scene moving at `velocity_m_per_line` (line frame; a conveyor's speed and direction), the
// target's centre crossing the view plane at the middle line.
ScanScene paper_scan_scene(ScanTargetKind kind, int lines, const Eigen::Vector3d& velocity_m_per_line, int triggers);

// A small scene for tests: an 800-pixel line camera (f = 2000, v0 = 400) 0.5 m from the target,
// 0.2 mm per line over `lines`; frame camera 800 x 600, fx = fy = 1500, line_from_frame t = (0,
// -0.02 m, 0); a 9 x 6 chessboard of 10 mm squares, or the real pattern scaled by 0.4; frames every
// lines / 6 lines.
ScanScene small_scan_scene(ScanTargetKind kind, int lines = 600);

}  // namespace lscal
