// lscal rectify: a scan resampled onto a metric grid of its target plane, and the map of each output
// pixel's position uncertainty.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <opencv2/core.hpp>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/motion/rectification.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_directory.h"
#include "lscal/calib/session/scan_plane.h"

namespace lscal::cli {

namespace {
const char* kRectifyHelp = R"(usage: lscal rectify SCAN --rig RIG --plane PLANE --pixel MM --out METRIC.png [options]

Resamples the scan image SCAN (rows = lines; or a scan directory, e.g. a session's scans/ID, whose
chunks are put together) onto a grid of the target plane: output pixel (col,
row) is the target point origin + MM * (col, row) (X along the columns, Y along the rows), its value
the scan's at project_to_scan of that point (linear interpolation; 0 outside the scan). PLANE is the
plane file that lscal calibrate-motion --out writes (docs/scan-format.md, "Plane file"): the
target's pose at line 0, V, the line camera, the covariance. RIG is the rig it was calibrated
with (its line sensor must match the scan's width).

options:
  --rig RIG              the rig file (required)
  --plane PLANE          the plane file (required)
  --pixel MM             output pixel side on the target plane, millimetres (required)
  --out METRIC.png       the rectified image (same bit depth as the scan)
  --region X0,Y0,X1,Y1   the part of the target plane to resample, millimetres (default: all the
                         scan sees)
  --sigma-map FILE.tiff  also write each output pixel's position uncertainty in mm (32-bit float
                         TIFF; NaN outside the scan): sqrt(trace(J C J^T)) from the plane file's
                         covariance of every calibrated parameter
  --sigma-step N         compute the sigma map every N output pixels, interpolated (default 16)
)";
}  // namespace

int run_rectify(const Argv& argv) {
  auto args = Args::parse(argv, {"help"}, {"rig", "plane", "pixel", "out", "region", "sigma-map", "sigma-step"});
  if (!args) return report_error("rectify", args.error());
  if (args->flag("help")) {
    std::cout << kRectifyHelp;
    return kExitOk;
  }
  if (args->positional().size() != 1)
    return report_error("rectify", Error(ErrorCode::kInvalidArgument, "give one scan image (lscal rectify SCAN --rig RIG --plane PLANE ...)"));
  for (const char* o : {"rig", "plane", "pixel", "out"})
    if (!args->get(o))
      return report_error("rectify", Error(ErrorCode::kInvalidArgument, std::string("--") + o + " is required (lscal rectify --help)"));
  auto pixel_mm = args->number("pixel", 0);
  auto step = args->integer("sigma-step", 16);
  if (!pixel_mm) return report_error("rectify", pixel_mm.error());
  if (!step) return report_error("rectify", step.error());
  if (!(*pixel_mm > 0)) return report_error("rectify", Error(ErrorCode::kInvalidArgument, "--pixel MM must be positive (millimetres)"));
  auto rig = load_rig_file(*args->get("rig"));
  if (!rig) return report_error("rectify", rig.error());
  auto plane = load_scan_plane(*args->get("plane"));
  if (!plane) return report_error("rectify", plane.error());
  const std::string scan_path = args->positional()[0];
  Expected<cv::Mat> scan = Error(ErrorCode::kInternal, "");
  if (std::filesystem::is_directory(scan_path)) {
    auto dir = load_scan_directory(scan_path);
    if (!dir) return report_error("rectify", dir.error());
    scan = read_scan_image(*dir);
  } else {
    scan = read_gray_image(scan_path);
  }
  if (!scan) return report_error("rectify", scan.error());
  ScanGeometry g = plane->geometry;
  if (rig->line_sensor_pixels > 0 && scan->cols != rig->line_sensor_pixels)
    return report_error("rectify", Error(ErrorCode::kInvalidArgument,
                                         scan_path + ": " + std::to_string(scan->cols) + " pixels per line, but " + *args->get("rig") +
                                             ": line_camera.sensor_pixels is " + std::to_string(rig->line_sensor_pixels) +
                                             " (is it the scan of this rig?)"));
  g.intrinsics.sensor_pixels = scan->cols;
  MetricGrid grid;
  if (const auto region = args->get("region")) {
    double x0, y0, x1, y1;
    char tail;
    if (std::sscanf(region->c_str(), "%lf,%lf,%lf,%lf%c", &x0, &y0, &x1, &y1, &tail) != 4 || !(x1 > x0) || !(y1 > y0))
      return report_error("rectify", Error(ErrorCode::kInvalidArgument, "--region '" + *region + "': must be X0,Y0,X1,Y1 in mm with X1 > X0, Y1 > Y0"));
    grid.pixel_m = *pixel_mm * 1e-3;
    grid.origin = Eigen::Vector2d(x0, y0) * 1e-3;
    grid.width = static_cast<int>(std::floor((x1 - x0) / *pixel_mm)) + 1;
    grid.height = static_cast<int>(std::floor((y1 - y0) / *pixel_mm)) + 1;
    if (Status s = grid.check(); !s) return report_error("rectify", s.error().with_context("--region"));
  } else {
    auto f = scan_footprint_grid(g, scan->rows, *pixel_mm * 1e-3);
    if (!f) return report_error("rectify", f.error());
    grid = *f;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto map = build_rectification_map(g, grid);
  if (!map) return report_error("rectify", map.error());
  const cv::Mat metric = rectify_scan(*scan, *map);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (Status s = write_image(*args->get("out"), metric); !s) return report_error("rectify", s.error());
  std::printf("%s: %d x %d at %.4g mm/px, origin (%.3f, %.3f) mm (map + remap %.1f ms)\n", args->get("out")->c_str(), grid.width,
              grid.height, *pixel_mm, grid.origin.x() * 1e3, grid.origin.y() * 1e3, ms);
  if (const auto sigma_path = args->get("sigma-map")) {
    if (plane->covariance.size() == 0)
      return report_error("rectify", Error(ErrorCode::kInvalidArgument,
                                           *args->get("plane") + ": covariance: missing, so there is no sigma map (write the plane file "
                                                                 "with lscal calibrate-motion --out)"));
    auto sigma = position_sigma_map(g, grid, plane->covariance, scan->rows, *step);
    if (!sigma) return report_error("rectify", sigma.error());
    double lo = 1e300, hi = 0;
    for (int r = 0; r < sigma->rows; ++r)
      for (int c = 0; c < sigma->cols; ++c) {
        const float v = sigma->at<float>(r, c);
        if (std::isfinite(v)) lo = std::min(lo, static_cast<double>(v)), hi = std::max(hi, static_cast<double>(v));
      }
    if (Status s = write_image(*sigma_path, *sigma); !s) return report_error("rectify", s.error());
    std::printf("%s: position sigma %.5f .. %.5f mm\n", sigma_path->c_str(), lo, hi);
  }
  return kExitOk;
}

}  // namespace lscal::cli
