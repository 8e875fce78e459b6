// Measurement in scans of a moving target (issue 13; model/scan_model.h): chessboard corners in a
// scan image, and the labelling of a detected corner grid.
//
// A scan of a planar chessboard moving at constant velocity is an anisotropically scaled and
// sheared (and, with perspective along the sensor, slightly projective) image of the board, so the
// frame chessboard detector (frame_calibration.h: findChessboardCorners + cornerSubPix, the
// sector-based detector when that fails) finds its corners as in a frame image. Scan coordinates
// are (u, v): u the row (line), v the column (sensor pixel); an image pixel (x, y) is (u = y, v = x).
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/calibration_targets.h"

namespace lscal {

// A chessboard grid (inner_cols x inner_rows, row-major) has four labellings that a detector may
// return: kIdentity, kRotate180 (both ends swapped), kMirrorCols (c -> cols-1-c), kMirrorRows
// (r -> rows-1-r). A frame camera sees only the first two (a print is not seen mirrored); a scan may
// show any (the sign of V_x flips the rows).
enum class GridLabelling { kIdentity, kRotate180, kMirrorCols, kMirrorRows };

// The grid relabelled: out[id] = grid[index of id under `labelling`].
std::vector<Eigen::Vector2d> relabel_grid(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& board,
                                          GridLabelling labelling);
// The labelling (among the first `count` of the enum: 2 for frames, 4 for scans) whose corners are
// nearest `predicted` (by id; non-finite entries are ignored), and the RMS distance it leaves.
struct GridMatch {
  GridLabelling labelling = GridLabelling::kIdentity;
  double rms = 0.0;
};
GridMatch match_grid(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& board,
                     const std::vector<Eigen::Vector2d>& predicted, int count = 4);
// The labelling whose corner 0 is nearest the image origin (first row and column): the convention
// when nothing predicts the board (docs/scan-format.md).
std::vector<Eigen::Vector2d> label_from_origin(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& board,
                                               int count = 4);

// Corners refined by cv::cornerSubPix on the image as floating point (no 8-bit rounding) with a
// (2 half + 1)^2 window: for rectified (metric) images whose squares span many pixels, a window
// wider than detect_chessboard's (<= 21 px) averages the resampling's phase errors.
std::vector<Eigen::Vector2d> refine_corners(const cv::Mat& image, const std::vector<Eigen::Vector2d>& pixels, int half_window);

// Scan corners (u, v) refined as the crossing of the two edges through each corner: along each
// edge, at columns (rows) a few pixels either side of the corner, the edge's position is the
// centroid of the difference profile across it, and a line fitted through them; the lines
// intersect at the corner. The centroid of a sampled edge's differences is its position for any
// symmetric blur and the box of the pixel (it telescopes), so it has no pixel-phase bias, which
// cornerSubPix's gradient condition has on a scan's sharp, aliased rows (0.012 lines RMS, a scale
// error along u, at blur 1 px). spacing_px: the smallest corner spacing along u or v; it bounds
// the windows. A corner whose refinement fails (no contrast, too near the border) is kept as given.
std::vector<Eigen::Vector2d> refine_scan_corners(const cv::Mat& scan, const std::vector<Eigen::Vector2d>& uv, double spacing_px);

// Chessboard corners of a scan, (u, v) per corner, labelled from the origin. kNotFound when the board
// is not found (too few corners in the scan, the board leaves the view, or the scan is too blurred).
Expected<std::vector<Eigen::Vector2d>> detect_scan_chessboard(const cv::Mat& scan, const ChessboardTarget& board);

// Chessboard corners (x, y) of a frame image, as detect_chessboard (frame_calibration.h) finds and
// orders them, refined by refine_scan_corners on the image at its own depth (no 8-bit copy): the
// trigger frames' corners of a motion calibration. cornerSubPix's pixel-phase bias is the same in
// every trigger frame when the board moves by whole squares between triggers, so it does not
// average out of V (measured: the joint V_x at 2x its CRLB; docs/method.md, "Rendered scans").
// Needs the board's edges within about 45 degrees of the image axes; a corner whose refinement
// fails keeps cornerSubPix's position.
Expected<std::vector<Eigen::Vector2d>> detect_frame_chessboard_edges(const cv::Mat& image, const ChessboardTarget& board);

}  // namespace lscal
