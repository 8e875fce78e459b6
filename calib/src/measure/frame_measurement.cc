#include "lscal/calib/measure/frame_measurement.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/core/singular_vectors.h"

namespace lscal {

Status MarkerDetectionOptions::check() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, "marker detection options: " + field + " " + why));
  };
  if (!(smoothing_sigma_px >= 0.5 && smoothing_sigma_px <= 10)) return bad("smoothing_sigma_px", "must be in [0.5, 10]");
  if (max_candidates < 4 || max_candidates > 64) return bad("max_candidates", "must be in [4, 64]");
  if (!(min_contrast > 0 && min_contrast < 1)) return bad("min_contrast", "must be in (0, 1)");
  if (!(match_tolerance_px > 0 && match_tolerance_px < 50)) return bad("match_tolerance_px", "must be in (0, 50)");
  if (!(min_photometric_agreement > 0.5 && min_photometric_agreement <= 1))
    return bad("min_photometric_agreement", "must be in (0.5, 1]");
  if (!(max_pose_rms_px > 0)) return bad("max_pose_rms_px", "must be > 0");
  if (min_markers < 4) return bad("min_markers", "must be at least 4 (four markers fix the pattern's pose)");
  if (bit_depth != 0 && (bit_depth < 8 || bit_depth > 16)) return bad("bit_depth", "must be 0 (from the image) or 8..16");
  return Status::ok();
}

namespace {

// The tuning of each step, named once. They describe the X-corner and the printed pattern, not
// the scene, which is why they are not options (MarkerDetectionOptions holds those).

// 1. Candidates.
constexpr int kBorderPx = 12;                 // saddles nearer the image border are not searched
constexpr int kNonMaximumWindowPx = 7;        // a saddle must be the strongest in this square
// Threshold on -det H: this fraction of the |Ixy| an ideal X-corner of min_contrast gives.
constexpr double kSaddleThresholdFraction = 0.3;
// Markers are printed alike: saddles weaker than this fraction of the M-th strongest are junctions.
constexpr double kWeakSaddleFraction = 0.02;
constexpr int kCircleSamples = 40;                        // the X-corner test: samples per circle,
constexpr double kCircleRadiiPx[] = {3.5, 5.0, 7.0, 10.0};  // on circles of these radii,
constexpr int kAntipodalToleranceSamples = 3;             // transitions this close to opposite,
constexpr int kMinSectorSamples = 4;                      // sectors at least this wide (> 36 degrees)
constexpr int kSaddleFitHalfWidthPx = 2;                  // the quadratic of the initial saddle: 5 x 5
constexpr double kMaxSaddleShiftPx = 1.5;                 // a quadratic's saddle further off is ignored

// 2. Identity.
constexpr int kMinEvidenceMarkers = 5;       // four points fit any homography: a fifth is geometric evidence
constexpr int kMinPhotometricPoints = 20;    // test points inside the image for a layout to count
// Toner reflects well under a third of what paper does, whatever the light: a dark test point is
// darker than its bright partner by this fraction of the bright one, and by this much of full scale.
constexpr double kMinDarkToBrightRatio = 0.35;
constexpr double kMinDarkToBrightStep = 0.02;
constexpr double kTriangleSamplesAlong[] = {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};  // fractions of w
constexpr double kTriangleSamplesAcross[] = {0.25, 0.5, 0.75};                    // of the height there

// 3. Subpixel fit.
constexpr double kWindowFraction = 0.65;     // of the distance to the nearest square edge
constexpr int kMinWindowHalfWidthPx = 3;
constexpr int kMaxWindowHalfWidthPx = 12;
constexpr double kInitialBlurPx = 1.2;       // the model's edge blur s, to start with
constexpr double kInitialContrastScalePx = 1.7;  // of the erf products that give b its first value
constexpr double kMinBlurPx = 0.3;
constexpr double kMaxBlurPx = 8.0;
constexpr int kMaxFitIterations = 60;        // Levenberg-Marquardt: iterations,
constexpr double kInitialDamping = 1e-3;     // damping at the start,
constexpr double kDampingDown = 0.3;         // after a step that lowered the cost,
constexpr double kDampingUp = 10.0;          // after one that did not,
constexpr double kMinDamping = 1e-10;
constexpr double kMaxDamping = 1e8;          // (giving up above)
constexpr double kConvergedStepPx = 1e-7;    // done when the corner moves less and
constexpr double kConvergedRelativeGain = 1e-12;  // the cost falls less than this, relative
constexpr double kMaxCornerShiftPx = 2.0;    // a fit that moves the corner further has failed
constexpr double kMinSineBetweenEdges = 0.25;  // edge lines nearer parallel (< 14.5 degrees): failed

struct Candidate {
  Eigen::Vector2d pixel;
  Eigen::Vector2d normalised;
  double response = 0;
};

double bilinear(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return std::nan("");
  const double fx = x - x0, fy = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// An X-corner shows, on a circle around it, two opposite dark arcs: four transitions in two
// antipodal pairs (the two edge lines through the centre). Corners of single shapes show two.
bool looks_like_x_corner(const cv::Mat& smooth, const Eigen::Vector2d& c, double min_contrast) {
  constexpr int kSamples = kCircleSamples;
  for (double r : kCircleRadiiPx) {
    double s[kSamples];
    double lo = 1e9, hi = -1e9;
    bool inside = true;
    for (int k = 0; k < kSamples; ++k) {
      const double a = 2 * M_PI * k / kSamples;
      s[k] = bilinear(smooth, c.x() + r * std::cos(a), c.y() + r * std::sin(a));
      if (std::isnan(s[k])) inside = false;
      lo = std::min(lo, s[k]);
      hi = std::max(hi, s[k]);
    }
    if (!inside || hi - lo < min_contrast) continue;
    const double mid = 0.5 * (lo + hi);
    std::vector<int> changes;
    for (int k = 0; k < kSamples; ++k)
      if ((s[k] > mid) != (s[(k + 1) % kSamples] > mid)) changes.push_back(k);
    if (changes.size() != 4) continue;
    auto antipodal = [&](int i, int j) {
      const int d = std::abs(changes[j] - changes[i]);
      return std::abs(d - kSamples / 2) <= kAntipodalToleranceSamples;
    };
    // Vertical angles are equal, and a tilt of 60 degrees narrows a right angle to no less than 53:
    // slivers (where the triangles touch) are not X-corners.
    bool wide = true;
    for (int i = 0; i < 4; ++i)
      if ((changes[(i + 1) % 4] - changes[i] + kSamples) % kSamples < kMinSectorSamples) wide = false;
    if (wide && antipodal(0, 2) && antipodal(1, 3)) return true;
  }
  return false;
}

// Saddle of a quadratic fitted to the 5x5 neighbourhood (initial subpixel position).
Eigen::Vector2d quadratic_saddle(const cv::Mat& smooth, int x, int y) {
  constexpr int kHw = kSaddleFitHalfWidthPx, kN = (2 * kHw + 1) * (2 * kHw + 1);
  Eigen::Matrix<double, kN, 6> A;
  Eigen::Matrix<double, kN, 1> b;
  int k = 0;
  for (int dy = -kHw; dy <= kHw; ++dy)
    for (int dx = -kHw; dx <= kHw; ++dx, ++k) {
      A.row(k) << dx * dx, dx * dy, dy * dy, dx, dy, 1.0;
      b[k] = smooth.at<float>(y + dy, x + dx);
    }
  const Eigen::Matrix<double, 6, 1> q = A.colPivHouseholderQr().solve(b);
  Eigen::Matrix2d H;
  H << 2 * q[0], q[1], q[1], 2 * q[2];
  const Eigen::Vector2d g(q[3], q[4]);
  Eigen::Vector2d d = -H.inverse() * g;
  if (!d.allFinite() || d.norm() > kMaxSaddleShiftPx) d.setZero();
  return Eigen::Vector2d(x, y) + d;
}

bool strictly_convex_ccw(std::array<Eigen::Vector2d, 4>& q, std::array<int, 4>& idx) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : q) c += 0.25 * p;
  std::array<int, 4> order = {0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::atan2(q[a].y() - c.y(), q[a].x() - c.x()) < std::atan2(q[b].y() - c.y(), q[b].x() - c.x());
  });
  std::array<Eigen::Vector2d, 4> s;
  std::array<int, 4> si;
  for (int i = 0; i < 4; ++i) s[i] = q[order[i]], si[i] = idx[order[i]];
  double min_cross = 1e300, max_cross = -1e300, scale = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d e1 = s[(i + 1) % 4] - s[i], e2 = s[(i + 2) % 4] - s[(i + 1) % 4];
    const double cr = e1.x() * e2.y() - e1.y() * e2.x();
    min_cross = std::min(min_cross, cr);
    max_cross = std::max(max_cross, cr);
    scale = std::max(scale, e1.squaredNorm());
  }
  if (!(min_cross > 1e-3 * scale)) return false;  // also rejects near-collinear triples
  q = s, idx = si;
  return true;
}

// Homography from four point pairs (DLT, exact for four points).
bool homography4(const std::array<Eigen::Vector2d, 4>& src, const std::array<Eigen::Vector2d, 4>& dst, Eigen::Matrix3d& H) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double x = src[i].x(), y = src[i].y(), u = dst[i].x(), v = dst[i].y();
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b[2 * i] = u;
    b[2 * i + 1] = v;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  H << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0;
  return H.allFinite();
}

// Least-squares homography (normalised DLT) from all matches.
Eigen::Matrix3d homography_ls(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst) {
  auto normaliser = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& q : p) c += q / static_cast<double>(p.size());
    double d = 0;
    for (const auto& q : p) d += (q - c).norm() / static_cast<double>(p.size());
    const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
    Eigen::Matrix3d T;
    T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return T;
  };
  const Eigen::Matrix3d Ts = normaliser(src), Td = normaliser(dst);
  Eigen::MatrixXd A(2 * src.size(), 9);
  for (size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d s = Ts * src[i].homogeneous(), d = Td * dst[i].homogeneous();
    A.row(2 * i) << s.x(), s.y(), 1, 0, 0, 0, -d.x() * s.x(), -d.x() * s.y(), -d.x();
    A.row(2 * i + 1) << 0, 0, 0, s.x(), s.y(), 1, -d.y() * s.x(), -d.y() * s.y(), -d.y();
  }
  const Eigen::VectorXd h = null_vector(A);
  Eigen::Matrix3d H;
  H << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  return Td.inverse() * H * Ts;
}


struct Hypothesis {
  std::vector<int> assignment;  // candidate per pattern marker, -1 = not found
  int matched = 0;
  Eigen::Matrix3d H;            // pattern -> normalised image
  double agreement = 0;
  int tested = 0;
};

// Photometric test points of the printed pattern: (point, should be dark) in pairs that sit close
// together, so that uneven light cancels.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> photometric_pairs(const Pattern& p) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;  // (dark, bright)
  const double w = p.triangle_width, h = p.triangle_height, s = p.marker_size;
  for (int k = 0; k < p.num_triangles; ++k) {
    // Black triangle (0,kh),(w,kh),(0,(k+1)h); above its hypotenuse, the white one up to (k+1)h.
    for (double f : kTriangleSamplesAlong) {
      const double x = f * w, top = (k + 1) * h - (h / w) * x;
      for (double g : kTriangleSamplesAcross)
        pairs.emplace_back(Eigen::Vector2d(x, k * h + g * (top - k * h)), Eigen::Vector2d(x, top + g * ((k + 1) * h - top)));
    }
  }
  for (const auto& m : p.markers) {
    const Eigen::Vector2d c = m.centre;
    pairs.emplace_back(c + 0.5 * s * Eigen::Vector2d(1, 1), c + 0.5 * s * Eigen::Vector2d(1, -1));
    pairs.emplace_back(c + 0.5 * s * Eigen::Vector2d(-1, -1), c + 0.5 * s * Eigen::Vector2d(-1, 1));
  }
  return pairs;
}

Eigen::Vector2d to_pixel(const FrameCamera& cam, const Eigen::Matrix3d& H, const Eigen::Vector2d& pattern_point) {
  const Eigen::Vector3d x = H * pattern_point.homogeneous();
  if (!(x.z() > 0) && !(x.z() < 0)) return Eigen::Vector2d(-1e9, -1e9);
  return cam.project(Eigen::Vector3d(x.x() / x.z(), x.y() / x.z(), 1.0));
}

void score_photometric(const cv::Mat& smooth, const FrameCamera& cam, const Pattern& pattern, Hypothesis& hyp) {
  const auto pairs = photometric_pairs(pattern);
  int agree = 0, tested = 0;
  for (const auto& [dark, bright] : pairs) {
    const Eigen::Vector2d pd = to_pixel(cam, hyp.H, dark), pb = to_pixel(cam, hyp.H, bright);
    const double d = bilinear(smooth, pd.x(), pd.y()), b = bilinear(smooth, pb.x(), pb.y());
    if (std::isnan(d) || std::isnan(b)) continue;
    ++tested;
    if (b - d > kMinDarkToBrightRatio * b && b - d > kMinDarkToBrightStep) ++agree;
  }
  hyp.tested = tested;
  hyp.agreement = tested ? static_cast<double>(agree) / tested : 0.0;
}

struct CornerFit {
  Eigen::Vector2d pixel;
  Eigen::Matrix2d covariance;
  double contrast = 0;
  bool ok = false;
  std::string why;
};

// a + b E(d1/s) E(d2/s), E(z) = erf(z / sqrt 2), d_i the signed distances to the two edge lines
// through the corner (angles t1, t2), fitted to the raw pixels of a (2hw+1)^2 window.
CornerFit fit_x_corner(const cv::Mat& raw, Eigen::Vector2d p0, double t1, double t2, int hw) {
  CornerFit out;
  const int cx = static_cast<int>(std::lround(p0.x())), cy = static_cast<int>(std::lround(p0.y()));
  if (cx - hw < 0 || cy - hw < 0 || cx + hw >= raw.cols || cy + hw >= raw.rows) {
    out.why = "too close to the image border";
    return out;
  }
  std::vector<Eigen::Vector3d> px;  // x, y, value
  double mean = 0;
  for (int y = cy - hw; y <= cy + hw; ++y)
    for (int x = cx - hw; x <= cx + hw; ++x) {
      px.emplace_back(x, y, raw.at<float>(y, x));
      mean += raw.at<float>(y, x);
    }
  mean /= static_cast<double>(px.size());
  const int m = static_cast<int>(px.size());
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  // theta: x0 y0 t1 t2 a b s
  Vec7 th;
  th << p0.x(), p0.y(), t1, t2, mean, 0.0, kInitialBlurPx;
  {  // b from the quadrant between the lines' positive normals
    double num = 0, den = 0;
    for (const auto& q : px) {
      const double d1 = -std::sin(t1) * (q.x() - p0.x()) + std::cos(t1) * (q.y() - p0.y());
      const double d2 = -std::sin(t2) * (q.x() - p0.x()) + std::cos(t2) * (q.y() - p0.y());
      const double e = std::erf(d1 / kInitialContrastScalePx) * std::erf(d2 / kInitialContrastScalePx);
      num += e * (q.z() - mean);
      den += e * e;
    }
    th[5] = den > 0 ? num / den : 0.0;
  }
  const double kE = std::sqrt(2.0 / M_PI);
  auto eval = [&](const Vec7& t, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    r.resize(m);
    if (J) J->resize(m, 7);
    const double s1 = std::sin(t[2]), c1 = std::cos(t[2]), s2 = std::sin(t[3]), c2 = std::cos(t[3]), s = t[6];
    for (int i = 0; i < m; ++i) {
      const double dx = px[i].x() - t[0], dy = px[i].y() - t[1];
      const double d1 = -s1 * dx + c1 * dy, d2 = -s2 * dx + c2 * dy;
      const double u1 = d1 / s, u2 = d2 / s;
      const double E1 = std::erf(u1 / std::sqrt(2.0)), E2 = std::erf(u2 / std::sqrt(2.0));
      r[i] = t[4] + t[5] * E1 * E2 - px[i].z();
      if (!J) continue;
      const double D1 = kE * std::exp(-0.5 * u1 * u1), D2 = kE * std::exp(-0.5 * u2 * u2);
      const double b = t[5];
      (*J)(i, 0) = b * (D1 * s1 / s * E2 + E1 * D2 * s2 / s);
      (*J)(i, 1) = b * (-D1 * c1 / s * E2 - E1 * D2 * c2 / s);
      (*J)(i, 2) = b * D1 * E2 * (-c1 * dx - s1 * dy) / s;
      (*J)(i, 3) = b * E1 * D2 * (-c2 * dx - s2 * dy) / s;
      (*J)(i, 4) = 1.0;
      (*J)(i, 5) = E1 * E2;
      (*J)(i, 6) = b * (-D1 * u1 / s * E2 - E1 * D2 * u2 / s);
    }
  };
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  eval(th, r, &J);
  double cost = r.squaredNorm(), lambda = kInitialDamping;
  for (int it = 0; it < kMaxFitIterations; ++it) {
    const Eigen::Matrix<double, 7, 7> A = J.transpose() * J;
    const Vec7 g = J.transpose() * r;
    Eigen::Matrix<double, 7, 7> Ad = A;
    Ad.diagonal() += lambda * A.diagonal().cwiseMax(1e-12);
    const Vec7 step = Ad.ldlt().solve(-g);
    Vec7 cand = th + step;
    cand[6] = std::clamp(cand[6], kMinBlurPx, kMaxBlurPx);
    Eigen::VectorXd rc;
    eval(cand, rc, nullptr);
    if (rc.squaredNorm() < cost) {
      const double gain = cost - rc.squaredNorm();
      th = cand;
      cost = rc.squaredNorm();
      eval(th, r, &J);
      lambda = std::max(lambda * kDampingDown, kMinDamping);
      if (step.head<2>().norm() < kConvergedStepPx && gain < kConvergedRelativeGain * (1 + cost)) break;
    } else {
      lambda *= kDampingUp;
      if (lambda > kMaxDamping) break;
    }
  }
  out.pixel = th.head<2>();
  out.contrast = std::abs(th[5]) * 2;  // b is half the step from the dark to the bright squares
  if (!((out.pixel - p0).norm() < kMaxCornerShiftPx)) {
    out.why = "the corner fit moved " + std::to_string((out.pixel - p0).norm()) + " px";
    return out;
  }
  const double sin_between = std::abs(std::sin(th[3] - th[2]));
  if (sin_between < kMinSineBetweenEdges) {
    out.why = "the two edge lines are nearly parallel";
    return out;
  }
  const Eigen::Matrix<double, 7, 7> A = J.transpose() * J;
  const double var = cost / std::max(1, m - 7);
  const Eigen::Matrix<double, 7, 7> cov = A.inverse() * var;
  out.covariance = cov.topLeftCorner<2, 2>();
  if (!out.covariance.allFinite() || out.covariance.determinant() <= 0) {
    out.why = "its fit is singular";
    return out;
  }
  out.ok = true;
  return out;
}

std::string join_ids(const std::vector<int>& ids) {
  std::ostringstream s;
  for (size_t i = 0; i < ids.size(); ++i) s << (i ? ", " : "") << ids[i];
  return s.str();
}

// --- 1. Candidates ------------------------------------------------------------------------------

// Verified X-corners, strongest first, at most options.max_candidates; weak junctions dropped.
std::vector<Candidate> find_candidates(const cv::Mat& smooth, const FrameCamera& camera, int num_markers,
                                       const MarkerDetectionOptions& o) {
  // Saddle points: -det(Hessian) large and locally maximal.
  cv::Mat ixx, iyy, ixy, response;
  cv::Sobel(smooth, ixx, CV_32F, 2, 0, 3);
  cv::Sobel(smooth, iyy, CV_32F, 0, 2, 3);
  cv::Sobel(smooth, ixy, CV_32F, 1, 1, 3);
  response = ixy.mul(ixy) - ixx.mul(iyy);
  // An ideal X-corner of contrast C gives |Ixy| ~ 4 C / (2 pi sigma^2) with these Sobel kernels.
  const double s2 = o.smoothing_sigma_px * o.smoothing_sigma_px;
  const double ixy_min = 4.0 * o.min_contrast / (2 * M_PI * s2) * kSaddleThresholdFraction;
  const float threshold = static_cast<float>(ixy_min * ixy_min);
  cv::Mat dilated;
  cv::dilate(response, dilated,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kNonMaximumWindowPx, kNonMaximumWindowPx)));
  std::vector<Candidate> peaks;
  for (int y = kBorderPx; y < response.rows - kBorderPx; ++y) {
    const float* r = response.ptr<float>(y);
    const float* d = dilated.ptr<float>(y);
    for (int x = kBorderPx; x < response.cols - kBorderPx; ++x)
      if (r[x] > threshold && r[x] >= d[x]) peaks.push_back({Eigen::Vector2d(x, y), Eigen::Vector2d::Zero(), r[x]});
  }
  std::sort(peaks.begin(), peaks.end(), [](const Candidate& a, const Candidate& b) { return a.response > b.response; });
  std::vector<Candidate> cands;
  for (const Candidate& c : peaks) {
    if (static_cast<int>(cands.size()) >= o.max_candidates) break;
    if (!looks_like_x_corner(smooth, c.pixel, o.min_contrast)) continue;
    Candidate k = c;
    k.pixel = quadratic_saddle(smooth, static_cast<int>(c.pixel.x()), static_cast<int>(c.pixel.y()));
    k.normalised = camera.unproject(k.pixel);
    cands.push_back(k);
  }
  if (static_cast<int>(cands.size()) >= num_markers) {
    const double ref = cands[num_markers - 1].response;
    cands.erase(std::remove_if(cands.begin(), cands.end(),
                               [&](const Candidate& c) { return c.response < kWeakSaddleFraction * ref; }),
                cands.end());
  }
  return cands;
}

// --- 2. Identity --------------------------------------------------------------------------------

using Quad = std::pair<std::array<Eigen::Vector2d, 4>, std::array<int, 4>>;  // corners, their indices

// Every strictly convex quadrilateral of `points`, counter-clockwise, with the points' indices.
std::vector<Quad> convex_quads(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  std::vector<Quad> quads;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        for (int d = c + 1; d < n; ++d) {
          std::array<Eigen::Vector2d, 4> q = {points[a], points[b], points[c], points[d]};
          std::array<int, 4> idx = {a, b, c, d};
          if (strictly_convex_ccw(q, idx)) quads.emplace_back(q, idx);
        }
  return quads;
}

// The layout hypotheses: every candidate quadrilateral mapped onto marker quadrilaterals, each
// scored by the markers it explains and photometrically. Keyed by the assignment, so one identity
// is scored once.
class IdentitySearch {
 public:
  IdentitySearch(const std::vector<Candidate>& cands, const cv::Mat& smooth, const FrameCamera& camera,
                 const Pattern& pattern, const MarkerDetectionOptions& o)
      : cands_(cands), smooth_(smooth), camera_(camera), pattern_(pattern), o_(o),
        tol_(o.match_tolerance_px / std::max(camera.fx(), camera.fy())) {}

  Status run();
  const std::map<std::vector<int>, Hypothesis>& hypotheses() const { return hypotheses_; }
  // One identity, whichever candidates they picked: no candidate is a different marker in the two,
  // and at least four candidates (which fix the homography) are the same markers in both. They
  // may differ in which of two nearby candidates (a stray corner beside a marker) a marker took.
  bool same_identity(const Hypothesis& a, const Hypothesis& b) const;
  // The hypothesis that explains the most markers among those the image shows (ties: the better
  // photometric agreement), or null.
  const Hypothesis* best_passing() const;
  bool passes(const Hypothesis& h) const {
    return h.agreement >= o_.min_photometric_agreement && h.tested >= kMinPhotometricPoints;
  }

 private:
  void explore(const Quad& marker_quad, int min_matched);

  const std::vector<Candidate>& cands_;
  const cv::Mat& smooth_;
  const FrameCamera& camera_;
  const Pattern& pattern_;
  const MarkerDetectionOptions& o_;
  const double tol_;  // match_tolerance_px in normalised coordinates
  std::vector<Quad> cand_quads_;
  std::map<std::vector<int>, Hypothesis> hypotheses_;
};

Status IdentitySearch::run() {
  // Marker quadrilaterals (pattern) against candidate quadrilaterals (image), both
  // counter-clockwise in their own coordinates: a print seen from the front keeps its orientation.
  std::vector<Eigen::Vector2d> centres;
  for (const PatternMarker& m : pattern_.markers) centres.push_back(m.centre);
  std::vector<Quad> marker_quads = convex_quads(centres);
  if (marker_quads.empty()) return Error(ErrorCode::kInvalidArgument, "pattern: no four markers form a quadrilateral");
  // The quadrilateral of largest area first: with it, the search usually ends after one pass.
  std::sort(marker_quads.begin(), marker_quads.end(), [](const auto& x, const auto& y) {
    auto area = [](const std::array<Eigen::Vector2d, 4>& q) {
      double s = 0;
      for (int i = 0; i < 4; ++i) s += q[i].x() * q[(i + 1) % 4].y() - q[(i + 1) % 4].x() * q[i].y();
      return std::abs(s);
    };
    return area(x.first) > area(y.first);
  });
  // Image y points down: counter-clockwise in pattern (Y down too) is counter-clockwise here.
  std::vector<Eigen::Vector2d> normalised;
  for (const Candidate& c : cands_) normalised.push_back(c.normalised);
  cand_quads_ = convex_quads(normalised);

  // Layouts with geometric evidence (five markers or more) first; four-marker ones only if none passes.
  const int M = static_cast<int>(pattern_.markers.size());
  const int evidence = std::min(M, kMinEvidenceMarkers);
  explore(marker_quads[0], evidence);
  const Hypothesis* best = best_passing();
  if (!best || best->matched < M)
    for (size_t q = 1; q < marker_quads.size(); ++q) explore(marker_quads[q], evidence);
  if (!best_passing() && o_.min_markers < evidence)
    for (const Quad& q : marker_quads) explore(q, std::min(M, o_.min_markers));
  return Status::ok();
}

bool IdentitySearch::same_identity(const Hypothesis& a, const Hypothesis& b) const {
  int shared = 0;
  for (size_t i = 0; i < a.assignment.size(); ++i) {
    if (a.assignment[i] < 0) continue;
    for (size_t j = 0; j < b.assignment.size(); ++j)
      if (b.assignment[j] == a.assignment[i] && i != j) return false;
    shared += b.assignment[i] == a.assignment[i];
  }
  return shared >= 4;
}

void IdentitySearch::explore(const Quad& marker_quad, int min_matched) {
  const int M = static_cast<int>(pattern_.markers.size());
  const int K = static_cast<int>(cands_.size());
  const auto& [mq, mi] = marker_quad;
  for (const auto& [cq, ci] : cand_quads_) {
    for (int shift = 0; shift < 4; ++shift) {
      std::array<Eigen::Vector2d, 4> dst;
      for (int i = 0; i < 4; ++i) dst[i] = cq[(i + shift) % 4];
      Eigen::Matrix3d H;
      if (!homography4(mq, dst, H)) continue;
      Hypothesis h;
      h.assignment.assign(M, -1);
      for (int mk = 0; mk < M; ++mk) {
        const Eigen::Vector3d x = H * pattern_.markers[mk].centre.homogeneous();
        if (!(x.z() > 0)) continue;  // in front of the camera: H's scale sign follows the basis
        const Eigen::Vector2d pred = x.hnormalized();
        int best = -1;
        double bd = tol_;
        for (int k = 0; k < K; ++k) {
          const double dd = (cands_[k].normalised - pred).norm();
          if (dd < bd) bd = dd, best = k;
        }
        h.assignment[mk] = best;
      }
      // One candidate may explain one marker only.
      std::vector<int> used;
      for (int& a : h.assignment)
        if (a >= 0) {
          if (std::find(used.begin(), used.end(), a) != used.end()) a = -1;
          else used.push_back(a);
        }
      h.matched = static_cast<int>(used.size());
      if (h.matched < min_matched || hypotheses_.count(h.assignment)) continue;
      std::vector<Eigen::Vector2d> src, dstv;
      for (int mk = 0; mk < M; ++mk)
        if (h.assignment[mk] >= 0) src.push_back(pattern_.markers[mk].centre), dstv.push_back(cands_[h.assignment[mk]].normalised);
      h.H = homography_ls(src, dstv);
      if ((h.H * src[0].homogeneous()).z() < 0) h.H = -h.H;
      score_photometric(smooth_, camera_, pattern_, h);
      hypotheses_.emplace(h.assignment, h);
    }
  }
}

const Hypothesis* IdentitySearch::best_passing() const {
  const Hypothesis* best = nullptr;
  for (const auto& [key, h] : hypotheses_) {
    if (!passes(h)) continue;
    if (!best || h.matched > best->matched || (h.matched == best->matched && h.agreement > best->agreement)) best = &h;
  }
  return best;
}

// The one layout that explains the candidates and looks like the printed pattern; refuses to
// guess between two, and (require_all_markers) a layout with a marker missing.
Expected<Hypothesis> identify_markers(const std::vector<Candidate>& cands, const cv::Mat& smooth,
                                      const FrameCamera& camera, const Pattern& pattern,
                                      const MarkerDetectionOptions& o) {
  IdentitySearch search(cands, smooth, camera, pattern, o);
  if (Status s = search.run(); !s) return s.error();
  const Hypothesis* best = search.best_passing();
  if (!best) {
    double top = 0;
    int top_matched = 0;
    for (const auto& [key, h] : search.hypotheses()) top = std::max(top, h.agreement), top_matched = std::max(top_matched, h.matched);
    if (search.hypotheses().empty())
      return Error(ErrorCode::kNotFound, "layout does not match pattern: " + std::to_string(cands.size()) +
                                             " X-corners found, but no five of them map onto the marker layout");
    return Error(ErrorCode::kNotFound, "layout does not match pattern: " + std::to_string(top_matched) + " X-corners fit the "
                                       "marker layout, but the image does not show the triangles and marker squares there "
                                       "(photometric agreement " + std::to_string(static_cast<int>(100 * top)) + "%)");
  }
  // Never guess between two different identities that both look like the pattern.
  for (const auto& [key, h] : search.hypotheses()) {
    if (&h == best || !search.passes(h) || h.matched < best->matched || search.same_identity(h, *best)) continue;
    return Error(ErrorCode::kNotFound, "ambiguous: two different marker identities fit the image equally well (" +
                                           std::to_string(best->matched) +
                                           " markers each); make sure only one pattern is in view and that more of its "
                                           "markers and triangles are visible");
  }
  const int M = static_cast<int>(pattern.markers.size());
  std::vector<int> missing;
  for (int mk = 0; mk < M; ++mk)
    if (best->assignment[mk] < 0) missing.push_back(pattern.markers[mk].id);
  if (best->matched < o.min_markers)
    return Error(ErrorCode::kNotFound, std::to_string(best->matched) + " of " + std::to_string(M) + " markers identified, " +
                                           std::to_string(o.min_markers) + " needed (markers " + join_ids(missing) +
                                           " hidden, out of the image or in shadow?)");
  if (!missing.empty() && o.require_all_markers)
    return Error(ErrorCode::kNotFound, std::string(missing.size() == 1 ? "marker " : "markers ") + join_ids(missing) +
                                           " not found (" + std::to_string(best->matched) + " of " + std::to_string(M) +
                                           " identified): hidden, out of the image or in shadow?");
  return *best;
}

// --- 3. Subpixel fit ----------------------------------------------------------------------------

// The identified markers' corners fitted in the raw image, windows sized to stay inside the two
// squares; sorted by marker id, with their contrast.
Status fit_markers(const cv::Mat& raw, const std::vector<Candidate>& cands, const Hypothesis& layout,
                   const FrameCamera& camera, const Pattern& pattern, FrameMeasurement* out) {
  std::vector<MarkerObservation> markers;
  std::vector<double> contrast;
  for (size_t mk = 0; mk < pattern.markers.size(); ++mk) {
    const int k = layout.assignment[mk];
    if (k < 0) continue;
    const PatternMarker& pm = pattern.markers[mk];
    const Eigen::Vector2d c = to_pixel(camera, layout.H, pm.centre);
    const Eigen::Vector2d ex = to_pixel(camera, layout.H, pm.centre + Eigen::Vector2d(pattern.marker_size, 0));
    const Eigen::Vector2d ey = to_pixel(camera, layout.H, pm.centre + Eigen::Vector2d(0, pattern.marker_size));
    const Eigen::Vector2d exm = to_pixel(camera, layout.H, pm.centre - Eigen::Vector2d(pattern.marker_size, 0));
    const Eigen::Vector2d eym = to_pixel(camera, layout.H, pm.centre - Eigen::Vector2d(0, pattern.marker_size));
    const double reach = std::min({(ex - c).norm(), (ey - c).norm(), (exm - c).norm(), (eym - c).norm()});
    const int hw = std::clamp(static_cast<int>(std::floor(kWindowFraction * reach)), kMinWindowHalfWidthPx,
                              kMaxWindowHalfWidthPx);
    const double t1 = std::atan2(ex.y() - exm.y(), ex.x() - exm.x());  // edge line along pattern X
    const double t2 = std::atan2(ey.y() - eym.y(), ey.x() - eym.x());  // edge line along pattern Y
    const CornerFit fit = fit_x_corner(raw, cands[k].pixel, t1, t2, hw);
    if (!fit.ok) return Error(ErrorCode::kDegenerate, "marker " + std::to_string(pm.id) + ": subpixel fit failed: " + fit.why);
    MarkerObservation obs;
    obs.id = pm.id;
    obs.pixel = fit.pixel;
    obs.covariance = fit.covariance;
    markers.push_back(obs);
    contrast.push_back(fit.contrast);
  }
  std::vector<size_t> order(markers.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return markers[a].id < markers[b].id; });
  for (size_t i : order) out->markers.push_back(markers[i]), out->marker_contrast.push_back(contrast[i]);
  return Status::ok();
}

// --- 4. Pose ------------------------------------------------------------------------------------

// The pattern pose from the fitted markers; a reprojection RMS above max_pose_rms_px means the
// layout was not this pattern after all.
Expected<PoseEstimate> pattern_pose(const FrameCamera& camera, const Pattern& pattern,
                                    const std::vector<MarkerObservation>& markers, const MarkerDetectionOptions& o) {
  auto pose = estimate_pattern_pose(camera, pattern, markers);
  if (!pose) return pose.error();
  if (pose->rms_px > o.max_pose_rms_px)
    return Error(ErrorCode::kDegenerate, "layout does not match pattern: the markers' reprojection RMS is " +
                                             std::to_string(pose->rms_px) + " px after PnP (wrong pattern file, or a bent print?)");
  return pose;
}

}  // namespace

std::vector<std::vector<int>> marker_layout_symmetries(const Pattern& pattern) {
  std::vector<Eigen::Vector2d> centres;
  for (const PatternMarker& m : pattern.markers) centres.push_back(m.centre);
  const int M = static_cast<int>(centres.size());
  std::vector<std::vector<int>> out;
  std::vector<int> identity(static_cast<size_t>(M));
  for (int i = 0; i < M; ++i) identity[static_cast<size_t>(i)] = i;
  out.push_back(identity);
  const std::vector<Quad> quads = convex_quads(centres);
  if (quads.empty()) return out;
  double extent = 0;
  for (const auto& a : centres)
    for (const auto& b : centres) extent = std::max(extent, (a - b).norm());
  // Every symmetry maps the first counter-clockwise quadrilateral onto some counter-clockwise one.
  const auto& [base, base_idx] = quads[0];
  for (const auto& [q, idx] : quads)
    for (int shift = 0; shift < 4; ++shift) {
      std::array<Eigen::Vector2d, 4> dst;
      for (int i = 0; i < 4; ++i) dst[i] = q[(i + shift) % 4];
      Eigen::Matrix3d H;
      if (!homography4(base, dst, H)) continue;
      std::vector<int> perm(static_cast<size_t>(M), -1);
      bool ok = true;
      for (int i = 0; i < M && ok; ++i) {
        const Eigen::Vector3d x = H * centres[static_cast<size_t>(i)].homogeneous();
        ok = std::abs(x.z()) > 1e-12;
        for (int j = 0; j < M && ok; ++j)
          if ((x.hnormalized() - centres[static_cast<size_t>(j)]).norm() < 1e-6 * extent) perm[static_cast<size_t>(i)] = j;
        ok = ok && perm[static_cast<size_t>(i)] >= 0;
      }
      if (ok && perm != identity && std::find(out.begin(), out.end(), perm) == out.end()) out.push_back(perm);
    }
  return out;
}

Expected<FrameMeasurement> measure_frame(const cv::Mat& image, const FrameCamera& camera, const Pattern& pattern,
                                         const MarkerDetectionOptions& o) {
  if (Status s = o.check(); !s) return s.error();
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  if (Status s = camera.check(); !s) return s.error();
  if (image.empty()) return Error(ErrorCode::kInvalidArgument, "frame image: empty image");
  cv::Mat gray = image;
  if (image.channels() == 3 || image.channels() == 4)
    cv::cvtColor(image, gray, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  auto fs = image_full_scale(gray, o.bit_depth, "frame image");
  if (!fs) return fs.error();
  if (gray.cols != camera.width || gray.rows != camera.height)
    return Error(ErrorCode::kInvalidArgument, "frame image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                                                  " but the frame camera is " + std::to_string(camera.width) + "x" +
                                                  std::to_string(camera.height) + ": wrong camera or binning?");
  const int M = static_cast<int>(pattern.markers.size());
  cv::Mat raw, smooth;
  gray.convertTo(raw, CV_32F, 1.0 / *fs);
  cv::GaussianBlur(raw, smooth, cv::Size(0, 0), o.smoothing_sigma_px, 0, cv::BORDER_REPLICATE);

  FrameMeasurement out;
  const std::vector<Candidate> cands = find_candidates(smooth, camera, M, o);
  out.candidates = static_cast<int>(cands.size());
  if (cands.size() < 4) {
    double hi = 0;
    cv::minMaxLoc(gray, nullptr, &hi);
    const std::string hint = significant_bits_hint(gray, o.bit_depth, hi);
    return Error(ErrorCode::kNotFound, "no pattern in the frame image: " + std::to_string(cands.size()) +
                                           " X-corner marker(s) found, " + std::to_string(M) + " expected " +
                                           (hint.empty() ? "(out of view, out of focus, or too dark?)"
                                                         : "(too dark against 16 bits, " + hint + ")"));
  }
  auto layout = identify_markers(cands, smooth, camera, pattern, o);
  if (!layout) return layout.error();
  out.photometric_agreement = layout->agreement;
  for (size_t mk = 0; mk < pattern.markers.size(); ++mk)
    if (layout->assignment[mk] < 0) out.missing_markers.push_back(pattern.markers[mk].id);
  if (Status s = fit_markers(raw, cands, *layout, camera, pattern, &out); !s) return s.error();
  auto pose = pattern_pose(camera, pattern, out.markers, o);
  if (!pose) return pose.error();
  out.pose = *pose;
  return out;
}

}  // namespace lscal
