// lscal calibrate-frame: Zhang's calibration of the frame camera from chessboard or ChArUco images.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/session/rig_file.h"

namespace lscal::cli {

namespace {
const char* kCalibrateFrameHelp = R"(usage: lscal calibrate-frame --board COLSxROWS --square M --out RIG.yaml IMAGE...
       lscal calibrate-frame --charuco SQUARESXxSQUARESY --square M --marker M [--dictionary NAME]
                             --out RIG.yaml IMAGE...

Calibrates the frame camera (OpenCV: pinhole + k1 k2 p1 p2 [k3]) from chessboard or ChArUco images,
prints the RMS, the per-view errors and the parameters' standard deviations, and writes the
intrinsics as the frame_camera of the rig file RIG.yaml (created, or updated keeping everything
else). Views with RMS above --max-view-rms are dropped and listed. A ChArUco board may be partly
out of view or hidden: every identified corner counts.

options:
  --board CxR         chessboard: inner corners per row x per column (e.g. 9x6)
  --charuco SXxSY     ChArUco board (OpenCV 4.6 layout): squares per row x per column (e.g. 7x5)
  --square M          square side, metres
  --marker M          ChArUco marker side, metres
  --dictionary NAME   ChArUco markers' dictionary (default DICT_5X5_100; DICT_4X4_50 ... DICT_7X7_1000,
                      DICT_ARUCO_ORIGINAL, DICT_APRILTAG_16h5 ... 36h11)
  --min-corners N     ChArUco: views with fewer identified corners are not used (default 8)
  --out FILE          rig file to write
  --line-sensor-pixels N  the line-scan sensor's pixel count, needed to create a new rig file
  --k3                also estimate k3
  --max-view-rms PX   (default 2)
)";
}  // namespace

int run_calibrate_frame(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "k3"},
                          {"board", "charuco", "square", "marker", "dictionary", "min-corners", "out", "max-view-rms",
                           "line-sensor-pixels"});
  if (!args) return report_error("calibrate-frame", args.error());
  if (args->flag("help")) {
    std::cout << kCalibrateFrameHelp;
    return kExitOk;
  }
  FrameCalibrationOptions o;
  auto bad = [](const std::string& what) {
    return report_error("calibrate-frame", Error(ErrorCode::kInvalidArgument, what));
  };
  const auto board = args->get("board"), charuco = args->get("charuco");
  if (board.has_value() == charuco.has_value())
    return bad("give one of --board COLSxROWS (chessboard inner corners, e.g. 9x6) or --charuco SXxSY (ChArUco squares, e.g. 7x5)");
  auto square = args->number("square", 0.0);
  auto max_rms = args->number("max-view-rms", o.max_view_rms_px);
  if (!square) return report_error("calibrate-frame", square.error());
  if (!max_rms) return report_error("calibrate-frame", max_rms.error());
  char tail = 0;
  if (board) {
    if (std::sscanf(board->c_str(), "%dx%d%c", &o.target.inner_cols, &o.target.inner_rows, &tail) != 2)
      return bad("--board " + *board + ": COLSxROWS expected, e.g. 9x6");
    o.target.square = *square;
  } else {
    o.kind = FrameTargetKind::kCharuco;
    if (std::sscanf(charuco->c_str(), "%dx%d%c", &o.charuco.squares_x, &o.charuco.squares_y, &tail) != 2)
      return bad("--charuco " + *charuco + ": SQUARESXxSQUARESY expected, e.g. 7x5");
    auto marker = args->number("marker", 0.0);
    auto min_corners = args->integer("min-corners", o.min_charuco_corners);
    if (!marker) return report_error("calibrate-frame", marker.error());
    if (!min_corners) return report_error("calibrate-frame", min_corners.error());
    if (!args->get("marker")) return bad("--marker M (the ChArUco marker side, metres) is required with --charuco");
    o.charuco.square = *square;
    o.charuco.marker = *marker;
    o.charuco.dictionary = args->get_or("dictionary", o.charuco.dictionary);
    o.min_charuco_corners = *min_corners;
  }
  if (board && (args->get("marker") || args->get("dictionary") || args->get("min-corners")))
    return bad("--marker, --dictionary and --min-corners are for ChArUco boards (--charuco), not --board");
  o.max_view_rms_px = *max_rms;
  if (Status s = o.check(); !s) return report_error("calibrate-frame", s.error());
  o.fix_k3 = !args->flag("k3");
  const auto out = args->get("out");
  if (!out) return report_error("calibrate-frame", Error(ErrorCode::kInvalidArgument, "--out FILE is required"));
  // A new rig file must be complete (docs/session-format.md): it needs the line sensor's size.
  auto sensor_pixels = args->integer("line-sensor-pixels", 0);
  if (!sensor_pixels) return report_error("calibrate-frame", sensor_pixels.error());
  if (!std::filesystem::exists(*out) && *sensor_pixels <= 0)
    return bad(*out + " does not exist: give --line-sensor-pixels N (the line-scan sensor's pixel count) to create it, "
               "or --out an existing rig file");
  std::vector<cv::Mat> images;
  std::vector<std::string> ids;
  for (const auto& path : args->positional()) {
    auto img = read_gray_image(path);
    if (!img) return report_error("calibrate-frame", img.error());
    images.push_back(*img);
    ids.push_back(path);
  }
  auto result = calibrate_frame_camera(images, ids, o);
  if (!result) return report_error("calibrate-frame", result.error());
  const FrameCamera& c = result->camera;
  std::printf("RMS %.4f px over %zu views\n", result->rms_px, result->observations.size());
  static const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 9; ++i) std::printf("  %-3s %14.6f  +- %.6f\n", kNames[i], c.params[i], result->stddev[i]);
  for (const auto& v : result->views)
    std::printf("  %s: %s\n", v.id.c_str(),
                v.used ? ("RMS " + std::to_string(v.rms_px) + " px over " + std::to_string(v.points) + " corners").c_str()
                       : ("not used: " + v.rejection).c_str());
  // Into the rig file: an existing one keeps everything but its frame camera.
  RigFile rig;
  rig.rig_id = "rig";
  rig.line_sensor_pixels = *sensor_pixels;
  if (std::filesystem::exists(*out)) {
    auto existing = load_rig_file(*out);
    if (!existing) return report_error("calibrate-frame", existing.error().with_context("not overwriting"));
    rig = *existing;
  }
  rig.frame_camera = c;
  std::string text = rig_to_yaml(rig);
  std::ostringstream note;
  note << "# frame camera from lscal calibrate-frame: RMS " << result->rms_px << " px over " << result->observations.size()
       << " views; std dev fx " << result->stddev[0] << " fy " << result->stddev[1] << " cx " << result->stddev[2] << " cy "
       << result->stddev[3] << " px\n";
  if (Status s = write_file_atomically(*out, note.str() + text); !s) return report_error("calibrate-frame", s.error());
  std::printf("wrote %s\n", out->c_str());
  return kExitOk;
}

}  // namespace lscal::cli
