#include "lscal/calib/session/scan_measurement_io.h"

#include <algorithm>
#include <cmath>

#include "core/strprintf.h"
#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/measure/scan_measurement.h"

namespace lscal {

using detail::strprintf;

namespace {
// A scan made by another line camera than the rig's.
Status check_scan_width(const std::string& scan_name, const cv::Mat& scan_image, const CalibrationState& rig) {
  if (rig.camera.intrinsics.sensor_pixels > 0 && scan_image.cols != rig.camera.intrinsics.sensor_pixels)
    return Error(ErrorCode::kInvalidArgument,
                 strprintf("%s: %d pixels per line, but the rig's line camera has %d (is it the right rig file?)", scan_name.c_str(),
                           scan_image.cols, rig.camera.intrinsics.sensor_pixels));
  return {};
}

// A trigger frame made by another frame camera than the rig's.
Status check_frame_size(const std::string& frame_name, const cv::Mat& img, const CalibrationState& rig) {
  if (img.cols != rig.frame_camera.width || img.rows != rig.frame_camera.height)
    return Error(ErrorCode::kInvalidArgument,
                 strprintf("%s: %d x %d pixels, but the rig's frame camera is %d x %d (is it the right rig file?)",
                           frame_name.c_str(), img.cols, img.rows, rig.frame_camera.width, rig.frame_camera.height));
  return {};
}

// The name of part i of a scan in messages: names[i] (0: the scan, i > 0: its i-th frame), or a generic one.
std::string part_name(const std::vector<std::string>& names, size_t i) {
  return i < names.size() ? names[i] : (i == 0 ? std::string("scan") : "frame " + std::to_string(i));
}
}  // namespace

Expected<MeasuredScan> measure_chessboard_scan(const cv::Mat& scan_image, const std::vector<std::pair<double, cv::Mat>>& frames,
                                               const ChessboardTarget& board, const CalibrationState& rig,
                                               const MotionOptions& options, const std::vector<std::string>& names,
                                               double max_label_rms_px) {
  MeasuredScan out;
  const auto object = board.object_points();
  auto name = [&](size_t i) { return part_name(names, i); };
  std::vector<Eigen::Vector2d> previous;
  for (size_t k = 0; k < frames.size(); ++k) {
    const cv::Mat& img = frames[k].second;
    if (Status s = check_frame_size(name(k + 1), img, rig); !s) return s.error();
    auto found = detect_frame_chessboard_edges(img, board);
    if (!found) {
      out.notes.push_back(name(k + 1) + ": skipped: " + found.error().message);
      continue;
    }
    const std::vector<Eigen::Vector2d> labelled = previous.empty() ? label_from_origin(*found, board, 2)
                                                                   : relabel_grid(*found, board, match_grid(*found, board, previous, 2).labelling);
    previous = labelled;
    TriggerFrame f;
    f.line = frames[k].first;
    for (size_t i = 0; i < object.size(); ++i) f.points.push_back({object[i].head<2>(), labelled[i]});
    out.observations.frames.push_back(std::move(f));
  }
  const std::string scan_name = name(0);
  if (Status s = check_scan_width(scan_name, scan_image, rig); !s) return s.error();
  auto grid = detect_scan_chessboard(scan_image, board);
  if (!grid)
    return Error(ErrorCode::kNotFound,
                 scan_name + ": " + grid.error().message +
                     " (too few corners: the whole board must pass the view; check focus, light and the target's size)");
  std::vector<Eigen::Vector2d> labelled = *grid;
  if (out.observations.frames.size() >= 2) {
    auto motion = calibrate_motion_frames_only(rig, out.observations, options);
    if (!motion) return motion.error().with_context("labelling the scan's corners from the frames");
    std::vector<Eigen::Vector2d> predicted;
    ScanGeometry unbounded = motion->geometry;
    unbounded.intrinsics.sensor_pixels = 0;
    for (const auto& p : object) {
      auto uv = project_to_scan(unbounded, p.head<2>());
      predicted.push_back(uv ? *uv : Eigen::Vector2d::Constant(std::nan("")));
    }
    const GridMatch m = match_grid(*grid, board, predicted, 4);
    out.labelling_rms_px = m.rms;
    if (!(m.rms <= max_label_rms_px))
      return Error(ErrorCode::kDegenerate,
                   strprintf("%s: the scan's corners are %.1f px (RMS) from where the frames put them (at most %.1f): the frames "
                             "and the scan do not show one motion (wrong trigger lines, line clock or rig file?)",
                             scan_name.c_str(), m.rms, max_label_rms_px));
    labelled = relabel_grid(*grid, board, m.labelling);
    out.notes.push_back(strprintf("scan corners labelled by the frames' prediction (RMS %.2f px)", m.rms));
  } else {
    out.notes.push_back("fewer than 2 frames: scan corners labelled from the scan's origin");
  }
  for (size_t i = 0; i < object.size(); ++i) out.observations.scan_points.push_back({object[i].head<2>(), labelled[i]});
  return out;
}

Status PatternScanOptions::check() const {
  if (Status s = edges.check(); !s) return s.error().with_context("pattern scan: edges");
  if (Status s = markers.check(); !s) return s.error().with_context("pattern scan: markers");
  if (!(max_edge_offset_px > 0 && max_edge_offset_px <= 100))
    return Error(ErrorCode::kInvalidArgument, "pattern scan: max_edge_offset_px must be in (0, 100]");
  if (!(min_edge_separation_px >= 0 && min_edge_separation_px <= 1000))
    return Error(ErrorCode::kInvalidArgument, "pattern scan: min_edge_separation_px must be in [0, 1000]");
  if (row_step < 1) return Error(ErrorCode::kInvalidArgument, "pattern scan: row_step must be >= 1");
  if (min_rows < 1) return Error(ErrorCode::kInvalidArgument, "pattern scan: min_rows must be >= 1");
  return Status::ok();
}

namespace {

// The sensor coordinates of P_1..P_2n where row `row` cuts the pattern at the target's pose of that
// row (empty when the cut misses a feature line or a point is behind the camera).
std::vector<double> predicted_row_edges(const ScanGeometry& g, const Pattern& pattern, int row) {
  const Rigid3d pose = g.line_from_target_at(row);
  const Eigen::Matrix3d R = pose.rotation_matrix();
  // The view plane X_line = 0 on the target plane Z = 0: R00 X + R01 Y + t_x = 0.
  auto cut = cut_pattern(pattern, Eigen::Vector3d(R(0, 0), R(0, 1), pose.translation.x()));
  if (!cut) return {};
  std::vector<double> v;
  for (const Eigen::Vector2d& p : cut->points) {
    const Eigen::Vector3d q = pose * Eigen::Vector3d(p.x(), p.y(), 0);
    if (!(q.z() > 0)) return {};
    v.push_back(g.intrinsics.project_normalised(q.y() / q.z()));
  }
  return v;
}

}  // namespace

Expected<MeasuredScan> measure_pattern_scan(const cv::Mat& scan_image, const std::vector<std::pair<double, cv::Mat>>& frames,
                                            const Pattern& pattern, const CalibrationState& rig, const MotionOptions& options,
                                            const std::vector<std::string>& names, const PatternScanOptions& po) {
  if (Status s = po.check(); !s) return s.error();
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  MeasuredScan out;
  auto name = [&](size_t i) { return part_name(names, i); };
  for (size_t k = 0; k < frames.size(); ++k) {
    const cv::Mat& img = frames[k].second;
    if (Status s = check_frame_size(name(k + 1), img, rig); !s) return s.error();
    auto m = measure_frame(img, rig.frame_camera, pattern, po.markers);
    if (!m) {
      out.notes.push_back(name(k + 1) + ": skipped: " + m.error().message);
      continue;
    }
    TriggerFrame f;
    f.line = frames[k].first;
    for (const MarkerObservation& o : m->markers)
      if (const PatternMarker* pm = pattern.find_marker(o.id)) f.points.push_back({pm->centre, o.pixel});
    if (static_cast<int>(f.points.size()) < options.min_frame_points) {
      out.notes.push_back(strprintf("%s: skipped: %zu markers (%d needed)", name(k + 1).c_str(), f.points.size(), options.min_frame_points));
      continue;
    }
    out.observations.frames.push_back(std::move(f));
  }
  const std::string scan_name = name(0);
  if (Status s = check_scan_width(scan_name, scan_image, rig); !s) return s.error();
  if (out.observations.frames.size() < 2)
    return Error(ErrorCode::kDegenerate,
                 strprintf("%s: the pattern was found in %zu of %zu trigger frames; a pattern scan needs 2 (the frames-only motion "
                           "predicts the rows' edges and starts the joint estimate)",
                           scan_name.c_str(), out.observations.frames.size(), frames.size()));
  auto motion = calibrate_motion_frames_only(rig, out.observations, options);
  if (!motion) return motion.error().with_context("predicting the scan's edges from the frames");
  const ScanGeometry& g = motion->geometry;
  const int width = scan_image.cols;
  const int n_lines = pattern.num_lines();
  double offset_ss = 0;
  int predicted_rows = 0;
  for (int row = 0; row < scan_image.rows; row += po.row_step) {
    const std::vector<double> v = predicted_row_edges(g, pattern, row);
    if (static_cast<int>(v.size()) != n_lines) continue;
    const bool ascending = v.back() > v.front();
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    bool usable = sorted.front() >= po.max_edge_offset_px && sorted.back() <= width - 1 - po.max_edge_offset_px;
    for (size_t i = 1; i < sorted.size() && usable; ++i)
      if (sorted[i] - sorted[i - 1] < po.min_edge_separation_px) usable = false;
    if (!usable) continue;
    ++predicted_rows;
    EdgeDetectionOptions eo = po.edges;
    eo.order = ascending ? EdgeOrder::kL1AtLowV : EdgeOrder::kL1AtHighV;
    auto m = measure_line(scan_image.row(row), pattern, eo);
    bool ok = m && static_cast<int>(m->edges.size()) == n_lines;
    double ss = 0;
    for (int i = 0; ok && i < n_lines; ++i) {
      const EdgeObservation& e = m->edges[static_cast<size_t>(i)];
      const double d = e.v - v[static_cast<size_t>(e.line - 1)];
      if (e.line < 1 || e.line > n_lines || !(std::abs(d) <= po.max_edge_offset_px)) ok = false;
      ss += d * d;
    }
    if (!ok) {
      ++out.edge_rows_rejected;
      continue;
    }
    offset_ss += ss;
    ++out.edge_rows;
    for (const EdgeObservation& e : m->edges)
      out.observations.edge_points.push_back({static_cast<double>(row), e.v, pattern.feature_line(e.line)});
  }
  if (out.edge_rows < po.min_rows)
    return Error(ErrorCode::kNotFound,
                 strprintf("%s: the pattern's %d edges were found in %d rows (%d needed; %d rows where the frames put the pattern): "
                           "the whole pattern must pass the view; check focus, light and the trigger lines",
                           scan_name.c_str(), n_lines, out.edge_rows, po.min_rows, predicted_rows));
  out.edge_prediction_rms_px = std::sqrt(offset_ss / (static_cast<double>(out.edge_rows) * n_lines));
  out.notes.push_back(strprintf("pattern edges in %d rows (%d rows left out: edges not found or more than %.1f px from the frames' "
                                "prediction; RMS against it %.2f px)",
                                out.edge_rows, out.edge_rows_rejected, po.max_edge_offset_px, out.edge_prediction_rms_px));
  return out;
}

Expected<MeasuredScan> measure_scan_directory(const ScanDirectory& scan, const CalibrationState& rig,
                                              const MotionOptions& options, double max_label_rms_px) {
  const std::string scan_path = scan.recorded() ? scan.path(scan.journal) : scan.path(scan.image);
  auto img = read_scan_image(scan);
  if (!img) return img.error();
  std::vector<std::pair<double, cv::Mat>> frames;
  std::vector<std::string> names = {scan_path};
  for (const ScanTrigger& t : scan.triggers) {
    const std::string path = scan.path(t.frame);
    auto f = read_gray_image(path);
    if (!f) return f.error();
    frames.emplace_back(t.motion_line(), std::move(*f));
    names.push_back(path);
  }
  if (scan.target == ScanTargetKind::kPattern) {
    PatternScanOptions po;
    po.edges.bit_depth = img->depth() == CV_16U ? scan.significant_bits : 0;
    return measure_pattern_scan(*img, frames, scan.pattern, rig, options, names, po);
  }
  return measure_chessboard_scan(*img, frames, scan.board, rig, options, names, max_label_rms_px);
}

}  // namespace lscal
