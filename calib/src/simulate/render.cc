#include "lscal/calib/simulate/render.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <opencv2/imgproc.hpp>

#include "model/charuco_layout.h"
#include "simulate/render_internal.h"
#include "lscal/calib/model/calibration_targets.h"

namespace lscal {

Status RenderOptions::check() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, "render options: " + field + " " + why));
  };
  if (Status s = kBlurSigmaPxLimits.check("render options: blur_sigma_px", blur_sigma_px); !s) return s;
  if (Status s = kReadNoiseDnLimits.check("render options: read_noise_dn", read_noise_dn); !s) return s;
  if (!(full_well_electrons >= 1)) return bad("full_well_electrons", "must be >= 1");
  if (bit_depth != 8 && bit_depth != 12 && bit_depth != 16) return bad("bit_depth", "must be 8, 12 or 16");
  for (double r : {white, black, background})
    if (!(r >= 0 && r <= 1)) return bad("white/black/background", "must be fractions of full scale in [0, 1]");
  if (!(white > black)) return bad("white", "must be brighter than black");
  if (!(std::abs(illumination_gradient) < 2)) return bad("illumination_gradient", "must be in (-2, 2)");
  if (!(vignetting >= 0 && vignetting < 1)) return bad("vignetting", "must be in [0, 1)");
  if (supersampling < 1 || supersampling > 64) return bad("supersampling", "must be in [1, 64]");
  return Status::ok();
}

namespace internal {

Shade pattern_shade(const Pattern& p, double X, double Y) {
  const double sx = X + p.sheet_origin.x(), sy = Y + p.sheet_origin.y();
  if (sx < 0 || sy < 0 || sx > p.sheet_width || sy > p.sheet_height) return kBackground;
  const double w = p.triangle_width, h = p.triangle_height;
  if (X >= 0 && X <= w && Y >= 0 && Y <= p.height()) {
    const int k = std::min(static_cast<int>(std::floor(Y / h)), p.num_triangles - 1);
    if (Y <= -(h / w) * X + (k + 1) * h) return kBlack;
  }
  const double s = p.marker_size;
  for (const auto& m : p.markers) {
    const double dx = X - m.centre.x(), dy = Y - m.centre.y();
    // Two squares touching at the centre: quadrants (+,+) and (-,-).
    if (dx * dy >= 0 && std::abs(dx) <= s && std::abs(dy) <= s) return kBlack;
  }
  return kWhite;
}

Shade board_shade(const ChessboardTarget& b, double X, double Y) {
  const double q = b.square;
  // One square of white around the squares, then the background.
  if (X < -2 * q || Y < -2 * q || X > (b.inner_cols + 1) * q || Y > (b.inner_rows + 1) * q) return kBackground;
  if (X < -q || Y < -q || X > b.inner_cols * q || Y > b.inner_rows * q) return kWhite;
  const int c = static_cast<int>(std::floor(X / q)), r = static_cast<int>(std::floor(Y / q));
  return ((c + r) % 2 + 2) % 2 == 0 ? kBlack : kWhite;
}

// A ChArUco board on a white sheet with a one-square border: black squares, and in each white
// square a marker's black cells.
Shade charuco_shade(const CharucoTarget& b, const internal::CharucoLayout& layout, double X, double Y) {
  const double q = b.square;
  if (X < -q || Y < -q || X > (b.squares_x + 1) * q || Y > (b.squares_y + 1) * q) return kBackground;
  if (X < 0 || Y < 0 || X >= b.squares_x * q || Y >= b.squares_y * q) return kWhite;
  const int c = static_cast<int>(std::floor(X / q)), r = static_cast<int>(std::floor(Y / q));
  if (!layout.white[static_cast<size_t>(r * b.squares_x + c)]) return kBlack;
  for (const auto& m : layout.markers) {
    const double u = (X - m.origin.x()) / m.side, v = (Y - m.origin.y()) / m.side;
    if (u < 0 || v < 0 || u >= 1 || v >= 1) continue;
    const int i = std::min(static_cast<int>(u * m.cells), m.cells - 1), j = std::min(static_cast<int>(v * m.cells), m.cells - 1);
    return m.black[static_cast<size_t>(j * m.cells + i)] ? kBlack : kWhite;
  }
  return kWhite;
}

namespace {
Polygon rectangle(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

}  // namespace

PlanarTarget pattern_target(const Pattern& p) {
  PlanarTarget t;
  t.sheet = rectangle(-p.sheet_origin.x(), -p.sheet_origin.y(), p.sheet_width - p.sheet_origin.x(),
                      p.sheet_height - p.sheet_origin.y());
  const double w = p.triangle_width, h = p.triangle_height, s = p.marker_size;
  for (int k = 0; k < p.num_triangles; ++k) t.black.push_back({{0, k * h}, {w, k * h}, {0, (k + 1) * h}});
  for (const auto& m : p.markers) {
    const double x = m.centre.x(), y = m.centre.y();
    t.black.push_back(rectangle(x, y, x + s, y + s));
    t.black.push_back(rectangle(x - s, y - s, x, y));
  }
  t.index();
  return t;
}

PlanarTarget board_target(const ChessboardTarget& b) {
  PlanarTarget t;
  const double q = b.square;
  t.sheet = rectangle(-2 * q, -2 * q, (b.inner_cols + 1) * q, (b.inner_rows + 1) * q);
  for (int r = -1; r < b.inner_rows; ++r)
    for (int c = -1; c < b.inner_cols; ++c)
      if (((c + r) % 2 + 2) % 2 == 0) t.black.push_back(rectangle(c * q, r * q, (c + 1) * q, (r + 1) * q));
  t.index();
  return t;
}

PlanarTarget charuco_target(const CharucoTarget& b, const internal::CharucoLayout& layout) {
  PlanarTarget t;
  const double q = b.square;
  t.sheet = rectangle(-q, -q, (b.squares_x + 1) * q, (b.squares_y + 1) * q);
  for (int r = 0; r < b.squares_y; ++r)
    for (int c = 0; c < b.squares_x; ++c)
      if (!layout.white[static_cast<size_t>(r * b.squares_x + c)]) t.black.push_back(rectangle(c * q, r * q, (c + 1) * q, (r + 1) * q));
  // Each row of marker cells as runs of black cells: fewer polygons to clip against.
  for (const auto& m : layout.markers) {
    const double cell = m.side / m.cells;
    for (int j = 0; j < m.cells; ++j)
      for (int i = 0; i < m.cells;) {
        if (!m.black[static_cast<size_t>(j * m.cells + i)]) {
          ++i;
          continue;
        }
        int e = i;
        while (e < m.cells && m.black[static_cast<size_t>(j * m.cells + e)]) ++e;
        t.black.push_back(rectangle(m.origin.x() + i * cell, m.origin.y() + j * cell, m.origin.x() + e * cell,
                                    m.origin.y() + (j + 1) * cell));
        i = e;
      }
  }
  t.index();
  return t;
}

namespace {
Eigen::AlignedBox2d bounds_of(const Polygon& p) {
  Eigen::AlignedBox2d box;
  for (const auto& v : p) box.extend(v);
  return box;
}
}  // namespace

void PlanarTarget::index() {
  sheet_bounds = bounds_of(sheet);
  black_bounds.clear();
  Eigen::AlignedBox2d all;
  for (const auto& b : black) all.extend(black_bounds.emplace_back(bounds_of(b)));
  grid.clear();
  grid_cols = grid_rows = 0;
  if (black.empty()) return;
  // About one shape per cell, at most 256 x 256 cells.
  const Eigen::Vector2d size = all.sizes();
  grid_cell = std::max({std::sqrt(size.x() * size.y() / static_cast<double>(black.size())), size.x() / 256,
                        size.y() / 256, 1e-9});
  grid_origin = all.min();
  grid_cols = static_cast<int>(size.x() / grid_cell) + 1;
  grid_rows = static_cast<int>(size.y() / grid_cell) + 1;
  grid.assign(static_cast<size_t>(grid_cols) * static_cast<size_t>(grid_rows), {});
  for (int k = 0; k < static_cast<int>(black.size()); ++k) {
    const auto& b = black_bounds[static_cast<size_t>(k)];
    const auto lo = grid_cell_of(b.min()), hi = grid_cell_of(b.max());
    for (int r = lo[1]; r <= hi[1]; ++r)
      for (int c = lo[0]; c <= hi[0]; ++c) grid[static_cast<size_t>(r * grid_cols + c)].push_back(k);
  }
}

std::array<int, 2> PlanarTarget::grid_cell_of(const Eigen::Vector2d& p) const {
  // floor, then clamp: monotone in p, so a box that meets another covers a cell range that meets
  // the other's.
  const auto cell = [&](double x, double x0, int n) {
    const double c = std::floor((x - x0) / grid_cell);
    return static_cast<int>(std::clamp(c, 0.0, static_cast<double>(n - 1)));
  };
  return {cell(p.x(), grid_origin.x(), grid_cols), cell(p.y(), grid_origin.y(), grid_rows)};
}

namespace {
double signed_area(const Polygon& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

// Sutherland-Hodgman: `subject` clipped by the convex polygon `clip` (either orientation).
Polygon clip_polygon(Polygon subject, const Polygon& clip) {
  const double orient = signed_area(clip) >= 0 ? 1.0 : -1.0;
  for (size_t i = 0; i < clip.size() && !subject.empty(); ++i) {
    const Eigen::Vector2d a = clip[i], b = clip[(i + 1) % clip.size()];
    auto inside = [&](const Eigen::Vector2d& q) {
      return orient * ((b.x() - a.x()) * (q.y() - a.y()) - (b.y() - a.y()) * (q.x() - a.x())) >= 0;
    };
    Polygon out;
    for (size_t j = 0; j < subject.size(); ++j) {
      const Eigen::Vector2d& p = subject[j];
      const Eigen::Vector2d& q = subject[(j + 1) % subject.size()];
      const bool ip = inside(p), iq = inside(q);
      if (ip) out.push_back(p);
      if (ip != iq) {
        const Eigen::Vector2d d = q - p, e = b - a;
        const double den = d.x() * e.y() - d.y() * e.x();
        const double tt = den != 0 ? ((a.x() - p.x()) * e.y() - (a.y() - p.y()) * e.x()) / den : 0.0;
        out.push_back(p + tt * d);
      }
    }
    subject = std::move(out);
  }
  return subject;
}

double overlap_area(const Polygon& quad, const Eigen::AlignedBox2d& qbox, const Polygon& shape,
                    const Eigen::AlignedBox2d& sbox) {
  if (!qbox.intersects(sbox)) return 0.0;
  const Polygon c = clip_polygon(quad, shape);
  return c.size() < 3 ? 0.0 : std::abs(signed_area(c));
}

}  // namespace

// Mean level over a pixel footprint (a quadrilateral on the target): exact areas of overlap.
double footprint_level(const Polygon& quad, const PlanarTarget& t, const RenderOptions& o) {
  const double total = std::abs(signed_area(quad));
  if (!(total > 0)) return o.background;
  const Eigen::AlignedBox2d box = bounds_of(quad);
  const double sheet = std::min(1.0, overlap_area(quad, box, t.sheet, t.sheet_bounds) / total);
  double black = 0;
  if (!t.grid.empty()) {
    // The shapes listed in the cells the footprint's box covers, each once, in ascending order.
    const auto lo = t.grid_cell_of(box.min()), hi = t.grid_cell_of(box.max());
    std::vector<int> near;
    for (int r = lo[1]; r <= hi[1]; ++r)
      for (int c = lo[0]; c <= hi[0]; ++c) {
        const auto& cell = t.grid[static_cast<size_t>(r * t.grid_cols + c)];
        near.insert(near.end(), cell.begin(), cell.end());
      }
    if (lo != hi) {
      std::sort(near.begin(), near.end());
      near.erase(std::unique(near.begin(), near.end()), near.end());
    }
    for (int k : near)
      black += overlap_area(quad, box, t.black[static_cast<size_t>(k)], t.black_bounds[static_cast<size_t>(k)]);
  }
  black = std::min(black / total, sheet);
  return o.background * (1 - sheet) + o.white * (sheet - black) + o.black * black;
}

double shade_level(Shade s, const RenderOptions& o) {
  return s == kBlack ? o.black : s == kWhite ? o.white : o.background;
}

namespace {

// Undistorted normalised coordinates of a pixel by Newton's method on the full OpenCV model,
// started from `guess` (the neighbouring pixel's solution): two or three steps suffice.
Eigen::Vector2d undistort_from(const FrameCamera& cam, const Eigen::Vector2d& pixel, Eigen::Vector2d x) {
  for (int it = 0; it < 20; ++it) {
    const double p0[3] = {x.x(), x.y(), 1.0};
    double q0[2];
    project_frame_point(cam.params.data(), p0, q0);
    const Eigen::Vector2d r(q0[0] - pixel.x(), q0[1] - pixel.y());
    if (r.squaredNorm() < 1e-20) break;
    Eigen::Matrix2d J;
    const double h = 1e-7;
    for (int j = 0; j < 2; ++j) {
      double p1[3] = {x.x(), x.y(), 1.0};
      p1[j] += h;
      double q1[2];
      project_frame_point(cam.params.data(), p1, q1);
      J(0, j) = (q1[0] - q0[0]) / h;
      J(1, j) = (q1[1] - q0[1]) / h;
    }
    x -= J.inverse() * r;
  }
  return x;
}

bool has_distortion(const FrameCamera& cam) {
  for (int i = FrameCamera::kK1; i < FrameCamera::kNumParams; ++i)
    if (cam.params[i] != 0.0) return true;
  return false;
}

}  // namespace

// A planar target seen by the frame camera: pattern coordinates at every pixel corner, then the
// shared image formation (image_from_footprints).
template <typename ShadeFn>
Expected<cv::Mat> render_planar(const FrameCamera& cam, const Rigid3d& frame_from_target, const RenderOptions& o,
                                ShadeFn shade, const PlanarTarget& target) {
  if (Status s = o.check(); !s) return s.error();
  if (Status s = cam.check(); !s) return s.error();
  const int W = cam.width, H = cam.height;
  const Eigen::Matrix3d R = frame_from_target.rotation_matrix();
  const Eigen::Vector3d t = frame_from_target.translation;
  const Eigen::Vector3d normal = R.col(2);  // target Z in frame coordinates
  const double nt = normal.dot(t);
  const bool distorted = has_distortion(cam);

  // Target coordinates of pixel corners (u - 0.5, v - 0.5); NaN where the ray misses the target.
  cv::Mat corners(H + 1, W + 1, CV_64FC2);
  for (int j = 0; j <= H; ++j) {
    Eigen::Vector2d guess((-0.5 - cam.cx()) / cam.fx(), (j - 0.5 - cam.cy()) / cam.fy());
    for (int i = 0; i <= W; ++i) {
      const Eigen::Vector2d pix(i - 0.5, j - 0.5);
      Eigen::Vector2d x((pix.x() - cam.cx()) / cam.fx(), (pix.y() - cam.cy()) / cam.fy());
      if (distorted) x = guess = undistort_from(cam, pix, guess);
      const Eigen::Vector3d d(x.x(), x.y(), 1.0);
      const double nd = normal.dot(d);
      cv::Vec2d& out = corners.at<cv::Vec2d>(j, i);
      const double lambda = nd != 0 ? nt / nd : -1.0;
      if (!(lambda > 0)) {
        out = cv::Vec2d(std::nan(""), std::nan(""));
        continue;
      }
      const Eigen::Vector3d P = R.transpose() * (lambda * d - t);
      out = cv::Vec2d(P.x(), P.y());
    }
  }
  return image_from_footprints(corners, o, shade, target, o.blur_sigma_px, Vignetting::kRadial);
}

Expected<std::vector<EdgeObservation>> line_edge_truth(const LineScanIntrinsics& in, const Pattern& pattern,
                                                       const Rigid3d& line_from_pattern) {
  const Eigen::Matrix3d R = line_from_pattern.rotation_matrix();
  const Eigen::Vector3d t = line_from_pattern.translation;
  // The view plane X_line = 0 in pattern coordinates is R.row(0) . x + t.x = 0.
  const Eigen::Vector4d plane(R(0, 0), R(0, 1), R(0, 2), t.x());
  auto cut = cut_pattern_with_plane(pattern, plane);
  if (!cut) return cut.error().with_context("line-scan view plane");
  std::vector<EdgeObservation> truth;
  for (int i = 0; i < pattern.num_lines(); ++i) {
    const Eigen::Vector3d P(cut->points[i].x(), cut->points[i].y(), 0.0);
    const Eigen::Vector3d x = line_from_pattern * P;
    if (!(x.z() > 0)) return Error(ErrorCode::kDegenerate, "feature line L" + std::to_string(i + 1) + " is behind the line-scan camera");
    const double v = project_line_point(in.f, in.v0, in.k.data(), x.y(), x.z());
    if (!(v >= 0 && v <= in.sensor_pixels - 1))
      return Error(ErrorCode::kDegenerate, "P" + std::to_string(i + 1) + " at v = " + std::to_string(v) +
                                               " is outside the line-scan sensor (0.." + std::to_string(in.sensor_pixels - 1) + ")");
    truth.push_back({i + 1, v, 0.0});
  }
  return truth;
}

}  // namespace internal

using namespace internal;

Expected<RenderedLineCapture> render_line_capture(const LineScanCamera& camera, const Pattern& pattern,
                                                  const Rigid3d& frame_from_pattern, int lines,
                                                  const RenderOptions& o) {
  if (Status s = o.check(); !s) return s.error();
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  const LineScanIntrinsics& in = camera.intrinsics;
  if (Status s = in.check(); !s) return s.error().with_context("line-scan camera");
  if (in.sensor_pixels <= 0)
    return Error(ErrorCode::kInvalidArgument, "line-scan camera: sensor_pixels must be set to render a capture");
  if (lines < 1 || lines > 100000) return Error(ErrorCode::kInvalidArgument, "lines must be in [1, 100000]");

  RenderedLineCapture out;
  out.line_from_pattern = camera.line_from_frame * frame_from_pattern;
  auto truth = line_edge_truth(in, pattern, out.line_from_pattern);
  if (!truth) return truth.error();
  out.truth = std::move(*truth);

  // Radiance along the sensor, area-integrated over each pixel along v.
  const int N = in.sensor_pixels, ss = o.supersampling;
  const Rigid3d pattern_from_line = out.line_from_pattern.inverse();
  const Eigen::Matrix3d Rp = pattern_from_line.rotation_matrix();
  const Eigen::Vector3d o3 = pattern_from_line.translation;
  auto level_at = [&](double v) {
    auto s = in.unproject(v);
    if (!s) return o.background;
    const Eigen::Vector3d d = Rp * Eigen::Vector3d(0.0, *s, 1.0);
    const double lambda = d.z() != 0 ? -o3.z() / d.z() : -1.0;
    if (!(lambda > 0)) return o.background;
    const Eigen::Vector3d P = o3 + lambda * d;
    return shade_level(pattern_shade(pattern, P.x(), P.y()), o);
  };
  // The scene along v is piecewise constant: find its transitions (sub-intervals of 1/ss px,
  // bisection inside), then blur and integrate over each pixel in closed form, so that the
  // optical blur acts before the pixel's area integration, as in a camera.
  struct Transition { double v, step; };
  std::vector<Transition> transitions;
  const double margin = 8 * o.blur_sigma_px + 2;
  const double v_begin = -0.5 - margin, v_end = N - 0.5 + margin;
  const double first_level = level_at(v_begin);
  {
    double a = v_begin, la = first_level;
    const int steps = static_cast<int>(std::ceil((v_end - v_begin) * ss));
    for (int k = 1; k <= steps; ++k) {
      const double b = v_begin + static_cast<double>(k) / ss, lb = level_at(b);
      if (la != lb) {
        double lo = a, hi = b;
        for (int it = 0; it < 40; ++it) {
          const double m = 0.5 * (lo + hi);
          (level_at(m) == la ? lo : hi) = m;
        }
        transitions.push_back({lo, lb - la});
      }
      a = b, la = lb;
    }
  }
  auto G = [](double z) { return z * 0.5 * std::erfc(-z / std::sqrt(2.0)) + std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); };
  std::vector<double> radiance(N, first_level);
  for (const Transition& tr : transitions) {
    const int i0 = std::max(0, static_cast<int>(std::floor(tr.v - margin))), i1 = std::min(N - 1, static_cast<int>(std::ceil(tr.v + margin)));
    // Pixels past the transition's reach see all of the step.
    for (int i = i1 + 1; i < N; ++i) radiance[i] += tr.step;
    for (int i = i0; i <= i1; ++i) {
      double frac;  // fraction of pixel i that sees the level after the transition
      if (o.blur_sigma_px > 0) {
        const double sg = o.blur_sigma_px;
        frac = sg * (G((i + 0.5 - tr.v) / sg) - G((i - 0.5 - tr.v) / sg));
      } else {
        frac = std::clamp(i + 0.5 - tr.v, 0.0, 1.0);
      }
      radiance[i] += tr.step * frac;
    }
  }
  for (int i = 0; i < N; ++i) radiance[i] *= 1.0 + o.illumination_gradient * (i / static_cast<double>(N) - 0.5);
  const double c = 0.5 * (N - 1);
  for (int i = 0; i < N; ++i) radiance[i] *= 1.0 - o.vignetting * ((i - c) / c) * ((i - c) / c);

  Sensor sensor(o);
  out.image = sensor.image(lines, N);
  for (int l = 0; l < lines; ++l)
    for (int i = 0; i < N; ++i) Sensor::store(out.image, l, i, sensor.digitise(radiance[i]));
  return out;
}

Expected<RenderedFrame> render_frame(const FrameCamera& camera, const Pattern& pattern,
                                     const Rigid3d& frame_from_pattern, const RenderOptions& options) {
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  auto img = render_planar(camera, frame_from_pattern, options,
                           [&pattern](double X, double Y) { return pattern_shade(pattern, X, Y); },
                           pattern_target(pattern));
  if (!img) return img.error();
  RenderedFrame out;
  out.image = std::move(*img);
  for (const auto& m : pattern.markers) {
    const Eigen::Vector3d x = frame_from_pattern * Eigen::Vector3d(m.centre.x(), m.centre.y(), 0.0);
    if (x.z() <= 0) continue;
    MarkerObservation obs;
    obs.id = m.id;
    obs.pixel = camera.project(x);
    obs.covariance.setZero();
    out.truth.push_back(obs);
  }
  return out;
}

Expected<RenderedFrame> render_chessboard(const FrameCamera& camera, const ChessboardTarget& board,
                                          const Rigid3d& frame_from_board, const RenderOptions& options) {
  if (Status s = board.check(); !s) return s.error();
  auto img = render_planar(camera, frame_from_board, options,
                           [&board](double X, double Y) { return board_shade(board, X, Y); },
                           board_target(board));
  if (!img) return img.error();
  RenderedFrame out;
  out.image = std::move(*img);
  const auto pts = board.object_points();
  for (size_t i = 0; i < pts.size(); ++i) {
    MarkerObservation obs;
    obs.id = static_cast<int>(i);
    obs.pixel = camera.project(frame_from_board * pts[i]);
    obs.covariance.setZero();
    out.truth.push_back(obs);
  }
  return out;
}

Expected<RenderedCharuco> render_charuco(const FrameCamera& camera, const CharucoTarget& board,
                                        const Rigid3d& frame_from_board, const RenderOptions& options) {
  auto layout = internal::charuco_layout(board);
  if (!layout) return layout.error();
  auto img = render_planar(camera, frame_from_board, options,
                           [&board, &l = *layout](double X, double Y) { return charuco_shade(board, l, X, Y); },
                           charuco_target(board, *layout));
  if (!img) return img.error();
  RenderedCharuco out;
  out.image = std::move(*img);
  const auto pts = board.object_points();
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d x = frame_from_board * pts[i];
    if (x.z() <= 0) continue;
    MarkerObservation obs;
    obs.id = static_cast<int>(i);
    obs.pixel = camera.project(x);
    obs.covariance.setZero();
    // Only corners that land on the sensor are truth a detector can find.
    if (obs.pixel.x() < -0.5 || obs.pixel.y() < -0.5 || obs.pixel.x() > camera.width - 0.5 || obs.pixel.y() > camera.height - 0.5)
      continue;
    out.truth.push_back(obs);
  }
  for (const auto& m : layout->markers) {
    const Eigen::Vector3d c = frame_from_board * Eigen::Vector3d(m.origin.x() + 0.5 * m.side, m.origin.y() + 0.5 * m.side, 0);
    if (c.z() <= 0) continue;
    const Eigen::Vector2d p = camera.project(c);
    if (p.x() >= 0 && p.y() >= 0 && p.x() <= camera.width - 1 && p.y() <= camera.height - 1) ++out.markers_in_view;
  }
  return out;
}

}  // namespace lscal
