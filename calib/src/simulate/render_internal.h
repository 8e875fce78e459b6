// The renderer's shared image formation (private to simulate/): the targets' shades and polygons,
// the exact area integration of a pixel's footprint, blur, vignetting, noise and quantisation. The
// frame renderer (render.cc) and the scan renderer (render_scan.cc) differ only in how they map a
// pixel's corners onto the target; everything after that is image_from_footprints.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include "lscal/calib/model/calibration_targets.h"
#include "lscal/calib/model/line_camera.h"
#include "lscal/calib/model/observations.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/simulate/render.h"
#include "model/charuco_layout.h"

namespace lscal::internal {

// What the printed sheet reflects at a point of the target plane (metres, target coordinates).
enum Shade : uint8_t { kWhite, kBlack, kBackground };

Shade pattern_shade(const Pattern& p, double X, double Y);
Shade board_shade(const ChessboardTarget& b, double X, double Y);
Shade charuco_shade(const CharucoTarget& b, const CharucoLayout& layout, double X, double Y);

// The same targets as convex polygons, for the exact area of a pixel's footprint that each covers.
using Polygon = std::vector<Eigen::Vector2d>;
struct PlanarTarget {
  std::vector<Polygon> black;  // disjoint, all on the sheet
  Polygon sheet;               // white

  // Filled by index() (the builders below call it): each shape's bounding box, and a uniform grid
  // listing, per cell, the black shapes whose box meets it, in ascending order. A pixel's footprint
  // is then clipped only against the shapes near it, in the order of `black`, so the summed areas
  // are the same numbers as a pass over every shape (a ChArUco board has hundreds).
  void index();
  std::array<int, 2> grid_cell_of(const Eigen::Vector2d& p) const;  // (column, row), clamped
  std::vector<Eigen::AlignedBox2d> black_bounds;
  Eigen::AlignedBox2d sheet_bounds;
  Eigen::Vector2d grid_origin = Eigen::Vector2d::Zero();
  double grid_cell = 1.0;
  int grid_cols = 0, grid_rows = 0;
  std::vector<std::vector<int>> grid;  // grid_rows x grid_cols, row-major
};
PlanarTarget pattern_target(const Pattern& p);
PlanarTarget board_target(const ChessboardTarget& b);
PlanarTarget charuco_target(const CharucoTarget& b, const CharucoLayout& layout);

// Mean level over a pixel footprint (a quadrilateral on the target): exact areas of overlap.
double footprint_level(const Polygon& quad, const PlanarTarget& t, const RenderOptions& o);
double shade_level(Shade s, const RenderOptions& o);

// The exact edge coordinates v of P1..P2n that the line-scan camera sees with the pattern at
// line_from_pattern (EdgeObservation: line i, v, sigma 0). Fails when the view plane does not cut
// all 2n feature lines, or an edge lies behind the camera or off the sensor.
Expected<std::vector<EdgeObservation>> line_edge_truth(const LineScanIntrinsics& in, const Pattern& pattern,
                                                       const Rigid3d& line_from_pattern);

// Electrons -> noisy, quantised DN.
class Sensor {
 public:
  explicit Sensor(const RenderOptions& o) : o_(o), rng_(o.seed), fs_(o.full_scale()) {}
  double digitise(double fraction) {
    double e = std::max(fraction, 0.0) * o_.full_well_electrons;
    if (o_.shot_noise) {
      if (e < 50) {
        e = static_cast<double>(std::poisson_distribution<int>(e)(rng_));
      } else {
        e += std::sqrt(e) * normal_(rng_);
      }
    }
    e += o_.read_noise_dn / 255.0 * o_.full_well_electrons * normal_(rng_);
    return std::clamp(std::round(e / o_.full_well_electrons * fs_), 0.0, fs_);
  }
  cv::Mat image(int rows, int cols) const { return cv::Mat(rows, cols, o_.bit_depth == 8 ? CV_8U : CV_16U); }
  static void store(cv::Mat& img, int r, int c, double dn) {
    if (img.depth() == CV_8U) {
      img.at<uint8_t>(r, c) = static_cast<uint8_t>(dn);
    } else {
      img.at<uint16_t>(r, c) = static_cast<uint16_t>(dn);
    }
  }

 private:
  const RenderOptions& o_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double fs_;
};


// Vignetting of a 2-D sensor (frames: quadratic in the radius from the image centre) or of a line
// sensor (scans: quadratic along the columns v only, as render_line_capture).
enum class Vignetting { kRadial, kAlongColumns };

// The image formation after the geometry. `corners` ((H + 1) x (W + 1), CV_64FC2) holds the target
// coordinates of every pixel corner (NaN where the ray misses the target). A pixel whose corners and
// centre see one shade gets its level; any other gets the exact area of its footprint (the
// quadrilateral of its corners) covered by each shade. Then the illumination gradient (along the
// columns), the Gaussian blur (o.blur_sigma_px along the columns, blur_sigma_rows along the rows),
// vignetting, noise and quantisation.
template <typename ShadeFn>
cv::Mat image_from_footprints(const cv::Mat& corners, const RenderOptions& o, ShadeFn shade, const PlanarTarget& target,
                              double blur_sigma_rows, Vignetting vignetting) {
  const int H = corners.rows - 1, W = corners.cols - 1;
  cv::Mat radiance(H, W, CV_64F);
  for (int j = 0; j < H; ++j) {
    for (int i = 0; i < W; ++i) {
      const cv::Vec2d c00 = corners.at<cv::Vec2d>(j, i), c10 = corners.at<cv::Vec2d>(j, i + 1);
      const cv::Vec2d c01 = corners.at<cv::Vec2d>(j + 1, i), c11 = corners.at<cv::Vec2d>(j + 1, i + 1);
      double value;
      if (std::isnan(c00[0]) || std::isnan(c10[0]) || std::isnan(c01[0]) || std::isnan(c11[0])) {
        value = o.background;  // beyond the target's horizon
      } else {
        const cv::Vec2d centre = 0.25 * (c00 + c10 + c01 + c11);
        const Shade s0 = shade(centre[0], centre[1]);
        const bool uniform = shade(c00[0], c00[1]) == s0 && shade(c10[0], c10[1]) == s0 &&
                             shade(c01[0], c01[1]) == s0 && shade(c11[0], c11[1]) == s0;
        if (uniform) {
          value = shade_level(s0, o);
        } else {
          // Exact area of the footprint (the quadrilateral of the pixel's corners on the target; a
          // plane's perspective is linear to ~1e-4 px across one pixel) covered by each shade.
          value = footprint_level({Eigen::Vector2d(c00[0], c00[1]), Eigen::Vector2d(c10[0], c10[1]),
                                   Eigen::Vector2d(c11[0], c11[1]), Eigen::Vector2d(c01[0], c01[1])},
                                  target, o);
        }
      }
      radiance.at<double>(j, i) = value * (1.0 + o.illumination_gradient * (i / static_cast<double>(W) - 0.5));
    }
  }
  if (o.blur_sigma_px > 0 || blur_sigma_rows > 0) {
    // OpenCV takes a sigma of 0 as "from the kernel size": a tiny sigma is no blur along that axis.
    cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), std::max(o.blur_sigma_px, 1e-3), std::max(blur_sigma_rows, 1e-3),
                     cv::BORDER_REPLICATE);
  }

  Sensor sensor(o);
  cv::Mat img = sensor.image(H, W);
  const double cu = 0.5 * (W - 1), cv_ = 0.5 * (H - 1), rc2 = cu * cu + cv_ * cv_;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const double r2 = vignetting == Vignetting::kRadial ? ((i - cu) * (i - cu) + (j - cv_) * (j - cv_)) / rc2
                                                          : ((i - cu) / cu) * ((i - cu) / cu);
      Sensor::store(img, j, i, sensor.digitise(radiance.at<double>(j, i) * (1.0 - o.vignetting * r2)));
    }
  return img;
}

}  // namespace lscal::internal
