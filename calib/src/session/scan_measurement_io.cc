#include "lscal/calib/session/scan_measurement_io.h"

#include <cmath>

#include "core/strprintf.h"
#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/measure/scan_measurement.h"

namespace lscal {

using detail::strprintf;

Expected<MeasuredScan> measure_chessboard_scan(const cv::Mat& scan_image, const std::vector<std::pair<double, cv::Mat>>& frames,
                                               const ChessboardTarget& board, const CalibrationState& rig,
                                               const MotionOptions& options, const std::vector<std::string>& names,
                                               double max_label_rms_px) {
  MeasuredScan out;
  const auto object = board.object_points();
  auto name = [&](size_t i) { return i < names.size() ? names[i] : (i == 0 ? std::string("scan") : "frame " + std::to_string(i)); };
  std::vector<Eigen::Vector2d> previous;
  for (size_t k = 0; k < frames.size(); ++k) {
    const cv::Mat& img = frames[k].second;
    if (img.cols != rig.frame_camera.width || img.rows != rig.frame_camera.height)
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("%s: %d x %d pixels, but the rig's frame camera is %d x %d (is it the right rig file?)", name(k + 1).c_str(),
                             img.cols, img.rows, rig.frame_camera.width, rig.frame_camera.height));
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
  if (rig.camera.intrinsics.sensor_pixels > 0 && scan_image.cols != rig.camera.intrinsics.sensor_pixels)
    return Error(ErrorCode::kInvalidArgument,
                 strprintf("%s: %d pixels per line, but the rig's line camera has %d (is it the right rig file?)", scan_name.c_str(),
                           scan_image.cols, rig.camera.intrinsics.sensor_pixels));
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

Expected<MeasuredScan> measure_scan_directory(const ScanDirectory& scan, const CalibrationState& rig,
                                              const MotionOptions& options, double max_label_rms_px) {
  if (scan.target != ScanTargetKind::kChessboard)
    return Error(ErrorCode::kInvalidArgument,
                 scan.path("scan.json") + ": target.kind: pattern scans are not measured yet (use a chessboard scan)");
  const std::string scan_path = scan.recorded() ? scan.path(scan.journal) : scan.path(scan.image);
  auto img = read_scan_image(scan);
  if (!img) return img.error();
  std::vector<std::pair<double, cv::Mat>> frames;
  std::vector<std::string> names = {scan_path};
  for (const ScanTrigger& t : scan.triggers) {
    const std::string path = scan.path(t.frame);
    auto f = read_gray_image(path);
    if (!f) return f.error();
    frames.emplace_back(t.line, std::move(*f));
    names.push_back(path);
  }
  return measure_chessboard_scan(*img, frames, scan.board, rig, options, names, max_label_rms_px);
}

}  // namespace lscal
