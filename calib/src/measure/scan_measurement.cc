#include "lscal/calib/measure/scan_measurement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "lscal/calib/measure/frame_calibration.h"

namespace lscal {

std::vector<Eigen::Vector2d> relabel_grid(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& b,
                                          GridLabelling labelling) {
  const int C = b.inner_cols, R = b.inner_rows;
  std::vector<Eigen::Vector2d> out(grid.size());
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) {
      int sc = c, sr = r;
      switch (labelling) {
        case GridLabelling::kIdentity: break;
        case GridLabelling::kRotate180: sc = C - 1 - c, sr = R - 1 - r; break;
        case GridLabelling::kMirrorCols: sc = C - 1 - c; break;
        case GridLabelling::kMirrorRows: sr = R - 1 - r; break;
      }
      out[static_cast<size_t>(r * C + c)] = grid[static_cast<size_t>(sr * C + sc)];
    }
  return out;
}

GridMatch match_grid(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& b,
                     const std::vector<Eigen::Vector2d>& predicted, int count) {
  GridMatch best{GridLabelling::kIdentity, std::numeric_limits<double>::infinity()};
  for (int k = 0; k < count; ++k) {
    const auto l = static_cast<GridLabelling>(k);
    const auto g = relabel_grid(grid, b, l);
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < g.size() && i < predicted.size(); ++i) {
      if (!predicted[i].allFinite()) continue;
      sum += (g[i] - predicted[i]).squaredNorm();
      ++n;
    }
    const double rms = n > 0 ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
    if (rms < best.rms) best = {l, rms};
  }
  return best;
}

std::vector<Eigen::Vector2d> label_from_origin(const std::vector<Eigen::Vector2d>& grid, const ChessboardTarget& b,
                                               int count) {
  GridLabelling best = GridLabelling::kIdentity;
  double nearest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) {
    const auto l = static_cast<GridLabelling>(k);
    const auto g = relabel_grid(grid, b, l);
    // Corner 0 nearest the origin; between labellings that share it (a mirror about the diagonal is
    // not among them) the first wins.
    const double d = g.front().norm();
    if (d < nearest - 1e-9) nearest = d, best = l;
  }
  return relabel_grid(grid, b, best);
}

std::vector<Eigen::Vector2d> refine_corners(const cv::Mat& image, const std::vector<Eigen::Vector2d>& pixels, int half_window) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  std::vector<cv::Point2f> pts;
  for (const auto& q : pixels) pts.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  cv::cornerSubPix(f, pts, cv::Size(half_window, half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-6));
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : pts) out.emplace_back(p.x, p.y);
  return out;
}


namespace {

// The centroid of the signed difference profile I[k + 1] - I[k] (located at k + 0.5) over
// k in [c - R, c + R), sampled by `at(k)`; NaN when there is no edge (no contrast).
template <class At>
double difference_centroid(At at, int c, int R, int n) {
  if (c - R < 0 || c + R >= n) return std::nan("");
  double sum = 0, first = 0;
  for (int k = c - R; k < c + R; ++k) sum += at(k + 1) - at(k);
  const double s = sum >= 0 ? 1.0 : -1.0;
  double w = 0;
  for (int k = c - R; k < c + R; ++k) {
    const double d = s * (at(k + 1) - at(k));
    first += (k + 0.5) * d, w += d;
  }
  return w > 0 ? first / w : std::nan("");
}

// A least-squares line y = a + b x through (x, y); false with fewer than 4 points.
bool fit_line(const std::vector<Eigen::Vector2d>& xy, double* a, double* b) {
  if (xy.size() < 4) return false;
  Eigen::MatrixXd A(static_cast<Eigen::Index>(xy.size()), 2);
  Eigen::VectorXd y(static_cast<Eigen::Index>(xy.size()));
  for (size_t i = 0; i < xy.size(); ++i) A(static_cast<Eigen::Index>(i), 0) = 1, A(static_cast<Eigen::Index>(i), 1) = xy[i].x(), y[static_cast<Eigen::Index>(i)] = xy[i].y();
  const Eigen::Vector2d p = A.colPivHouseholderQr().solve(y);
  *a = p[0], *b = p[1];
  return std::isfinite(*a) && std::isfinite(*b);
}

}  // namespace

std::vector<Eigen::Vector2d> refine_scan_corners(const cv::Mat& scan, const std::vector<Eigen::Vector2d>& uv, double spacing_px) {
  cv::Mat f;
  scan.convertTo(f, CV_64F);
  const int H = f.rows, W = f.cols;
  const int R = std::clamp(static_cast<int>(0.08 * spacing_px), 4, 8);       // centroid half window
  const int gap = std::clamp(static_cast<int>(0.06 * spacing_px), 3, 6);     // skip the corner's own neighbourhood
  const int L = std::clamp(static_cast<int>(0.15 * spacing_px), 4, 14);      // edge samples per side
  std::vector<Eigen::Vector2d> out = uv;
  for (Eigen::Vector2d& q : out) {
    Eigen::Vector2d c = q;
    double b = 0, d = 0;  // slopes: edge A u = a + b (v - v0), edge B v = e + d (u - u0)
    bool ok = true;
    for (int it = 0; it < 3 && ok; ++it) {
      const int u0 = static_cast<int>(std::lround(c.x())), v0 = static_cast<int>(std::lround(c.y()));
      std::vector<Eigen::Vector2d> ea, eb;  // (v - v0, u) and (u - u0, v)
      for (int side : {-1, 1})
        for (int o = gap; o < gap + L; ++o) {
          const int v = v0 + side * o;
          if (v >= 0 && v < W) {
            const double up = c.x() + b * (v - c.y());
            const double e = difference_centroid([&](int k) { return f.at<double>(k, v); }, static_cast<int>(std::lround(up)), R, H);
            if (std::isfinite(e)) ea.emplace_back(v - c.y(), e - c.x());
          }
          const int u = u0 + side * o;
          if (u >= 0 && u < H) {
            const double vp = c.y() + d * (u - c.x());
            const double e = difference_centroid([&](int k) { return f.at<double>(u, k); }, static_cast<int>(std::lround(vp)), R, W);
            if (std::isfinite(e)) eb.emplace_back(u - c.x(), e - c.y());
          }
        }
      double A = 0, C = 0;
      if (!fit_line(ea, &A, &b) || !fit_line(eb, &C, &d) || !(std::abs(1 - b * d) > 0.5)) {
        ok = false;
        break;
      }
      const double x = (A + b * C) / (1 - b * d);
      const Eigen::Vector2d next = c + Eigen::Vector2d(x, C + d * x);
      if (!((next - q).norm() < 2.0)) {
        ok = false;
        break;
      }
      c = next;
    }
    if (ok) q = c;
  }
  return out;
}

namespace {

// The smallest spacing of neighbouring grid corners along either image axis: it bounds the
// refiner's windows.
double grid_spacing(const std::vector<Eigen::Vector2d>& uv, const ChessboardTarget& board) {
  double spacing = 1e9;
  for (int r = 0; r < board.inner_rows; ++r)
    for (int c = 0; c < board.inner_cols; ++c) {
      const size_t i = static_cast<size_t>(r * board.inner_cols + c);
      if (c + 1 < board.inner_cols) spacing = std::min(spacing, (uv[i + 1] - uv[i]).cwiseAbs().maxCoeff());
      if (r + 1 < board.inner_rows) spacing = std::min(spacing, (uv[i + static_cast<size_t>(board.inner_cols)] - uv[i]).cwiseAbs().maxCoeff());
    }
  return spacing;
}

}  // namespace

Expected<std::vector<Eigen::Vector2d>> detect_scan_chessboard(const cv::Mat& scan, const ChessboardTarget& board) {
  auto px = detect_chessboard(scan, board);
  if (!px) return px.error().with_context("scan");
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(px->size());
  for (const auto& p : *px) uv.emplace_back(p.y(), p.x());
  return label_from_origin(refine_scan_corners(scan, uv, grid_spacing(uv, board)), board, 4);
}

Expected<std::vector<Eigen::Vector2d>> detect_frame_chessboard_edges(const cv::Mat& image, const ChessboardTarget& board) {
  auto px = detect_chessboard(image, board);
  if (!px) return px.error();
  std::vector<Eigen::Vector2d> yx;
  yx.reserve(px->size());
  for (const auto& p : *px) yx.emplace_back(p.y(), p.x());
  std::vector<Eigen::Vector2d> out;
  out.reserve(yx.size());
  for (const auto& q : refine_scan_corners(image, yx, grid_spacing(yx, board))) out.emplace_back(q.y(), q.x());
  return out;
}

}  // namespace lscal
