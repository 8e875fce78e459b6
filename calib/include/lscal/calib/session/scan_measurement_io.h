// The measurement of a scan directory (scan_directory.h) into the motion estimators' observations
// (motion/scan_observations.h): chessboard corners in every trigger frame and in the scan; or, for
// lscal's triangle pattern, the pattern's markers in every trigger frame and its 2n edges in every
// scan row.
//
// Labelling (which detected corner is which board corner; scan_measurement.h): the first frame's
// grid from the image origin, each later frame's by the nearest of the previous frame's corners;
// then the frames-only motion estimate (calibrate_motion_frames_only) predicts where each board
// corner appears in the scan, and the scan grid takes the labelling (of its four) nearest that
// prediction. Without frames the scan grid is labelled from its origin.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/measure/frame_measurement.h"
#include "lscal/calib/measure/line_measurement.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/scan_observations.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal {

struct MeasuredScan {
  ScanObservations observations;
  std::vector<std::string> notes;  // frames skipped and why, the labelling's agreement
  double labelling_rms_px = -1;    // scan corners vs the frames-only prediction (-1: no prediction)
  // Pattern scans: rows whose 2n edges entered the observations, rows the prediction put on the
  // pattern but whose edges were not found or not where predicted, and the RMS of the accepted
  // edges against the frames-only prediction (px).
  int edge_rows = 0, edge_rows_rejected = 0;
  double edge_prediction_rms_px = -1;
};

// The same from images in memory: the scan and the (line, image) of each trigger frame; `names`
// (scan first, then one per frame) name them in notes and errors.
Expected<MeasuredScan> measure_chessboard_scan(const cv::Mat& scan, const std::vector<std::pair<double, cv::Mat>>& frames,
                                               const ChessboardTarget& board, const CalibrationState& rig,
                                               const MotionOptions& options, const std::vector<std::string>& names,
                                               double max_label_rms_px = 10.0);

// lscal's triangle pattern in a scan (docs/method.md, "Scans of moving targets"): every scan row is
// a cut of the pattern as in the static method, measured by the static line measurement
// (measure_line, line_measurement.h) on that one row; the trigger frames' markers by measure_frame.
//  1. The markers of every trigger frame (a frame whose pattern is not found is skipped, with a note).
//  2. The frames-only motion estimate (>= 2 frames needed: the edges alone do not start the joint
//     estimate) predicts each row's cut and its 2n edges P_1..P_2n; rows whose cut misses a feature
//     line (the pattern's ends, the rows through its markers), whose predicted edges leave the
//     sensor or come closer than min_edge_separation_px (the triangles' tips, where the blur mixes
//     two edges) are not measured.
//  3. measure_line on the row, with the edge order the prediction gives; a row whose 2n edges are not
//     all within max_edge_offset_px of the prediction is left out (counted in edge_rows_rejected).
struct PatternScanOptions {
  EdgeDetectionOptions edges;          // its order is set per row from the prediction
  MarkerDetectionOptions markers;
  double max_edge_offset_px = 3.0;
  double min_edge_separation_px = 8.0;
  int row_step = 1;                    // measure every row_step-th row
  int min_rows = 10;                   // fewer measured rows: an error (the pattern is not in the scan)
  Status check() const;
};
Expected<MeasuredScan> measure_pattern_scan(const cv::Mat& scan, const std::vector<std::pair<double, cv::Mat>>& frames,
                                            const Pattern& pattern, const CalibrationState& rig, const MotionOptions& options,
                                            const std::vector<std::string>& names, const PatternScanOptions& pattern_options = {});

// Errors name the file: an unreadable image, a scan whose size is not scan.json's, a board not found
// in the scan ("too few corners": the board left the view, or the scan is too blurred or dark), or
// a scan grid that matches no labelling of the frames' prediction within max_label_rms_px. A pattern
// scan is measured by measure_pattern_scan (bit depth: the directory's significant_bits).
Expected<MeasuredScan> measure_scan_directory(const ScanDirectory& scan, const CalibrationState& rig,
                                              const MotionOptions& options, double max_label_rms_px = 10.0);

}  // namespace lscal
