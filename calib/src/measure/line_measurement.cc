#include "lscal/calib/measure/line_measurement.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "lscal/calib/core/fixed_decimals.h"
#include "lscal/calib/measure/image_io.h"

namespace lscal {

Status EdgeDetectionOptions::check() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(Error(ErrorCode::kInvalidArgument, "edge detection options: " + field + " " + why));
  };
  if (!(derivative_sigma_px > 0 && derivative_sigma_px < 20)) return bad("derivative_sigma_px", "must be in (0, 20)");
  if (fit_half_width_px < 3 || fit_half_width_px > 50) return bad("fit_half_width_px", "must be in [3, 50]");
  if (!(min_edge_step > 0 && min_edge_step < 1)) return bad("min_edge_step", "must be in (0, 1)");
  if (!(max_saturated_fraction >= 0 && max_saturated_fraction <= 1)) return bad("max_saturated_fraction", "must be in [0, 1]");
  if (!(min_white_level >= 0 && min_white_level < 1)) return bad("min_white_level", "must be in [0, 1)");
  if (!(min_contrast > 0 && min_contrast < 1)) return bad("min_contrast", "must be in (0, 1)");
  if (bit_depth != 0 && (bit_depth < 8 || bit_depth > 16)) return bad("bit_depth", "must be 0 (from the image) or 8..16");
  return Status::ok();
}

namespace {

double median(std::vector<double> x) {
  if (x.empty()) return 0.0;
  const auto mid = x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2);
  std::nth_element(x.begin(), mid, x.end());
  return *mid;
}

double percentile(std::vector<double> x, double q) {
  const auto k = x.begin() + static_cast<std::ptrdiff_t>(std::clamp(q, 0.0, 1.0) * (x.size() - 1));
  std::nth_element(x.begin(), k, x.end());
  return *k;
}

double robust_sigma(const std::vector<double>& d) {
  const double m = median(d);
  std::vector<double> a(d.size());
  for (size_t i = 0; i < d.size(); ++i) a[i] = std::abs(d[i] - m);
  return 1.4826 * median(a);
}

struct Run {
  bool dark = false;
  int begin = 0, end = 0;  // samples [begin, end)
};

struct EdgeFit {
  double e = 0, sigma = 0, step = 0, blur = 0;
  bool ok = false;
  std::string why;
};

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); }
// Integral of Phi: d/dz G = Phi.
double integral_cdf(double z) { return z * normal_cdf(z) + normal_pdf(z); }

// Edge-spread function of a step blurred by a Gaussian (sigma s) and integrated over each pixel:
//   I(v) = a + c (v - x0) + b s [G((v + 1/2 - e) / s) - G((v - 1/2 - e) / s)],
// fitted by damped Gauss-Newton.
EdgeFit fit_edge(const std::vector<double>& p, int lo, int hi, double x0) {
  EdgeFit out;
  const int m = hi - lo + 1;
  if (m < 7) {
    out.why = "only " + std::to_string(m) + " samples between its neighbours";
    return out;
  }
  const int k = std::max(1, m / 4);
  double left = 0, right = 0;
  for (int i = 0; i < k; ++i) left += p[lo + i], right += p[hi - i];
  left /= k, right /= k;
  Eigen::Matrix<double, 5, 1> th(left, right - left, 0.0, x0, 1.0);
  auto residuals = [&](const Eigen::Matrix<double, 5, 1>& t, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    r.resize(m);
    if (J) J->resize(m, 5);
    for (int i = 0; i < m; ++i) {
      const double v = lo + i, zp = (v + 0.5 - t[3]) / t[4], zm = (v - 0.5 - t[3]) / t[4];
      const double box = t[4] * (integral_cdf(zp) - integral_cdf(zm));  // fraction past the edge
      r[i] = t[0] + t[2] * (v - x0) + t[1] * box - p[lo + i];
      if (J)
        (*J).row(i) << 1.0, box, v - x0, -t[1] * (normal_cdf(zp) - normal_cdf(zm)), t[1] * (normal_pdf(zp) - normal_pdf(zm));
    }
  };
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  residuals(th, r, &J);
  double cost = r.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix<double, 5, 5> A = J.transpose() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * r;
    Eigen::Matrix<double, 5, 5> Ad = A;
    Ad.diagonal() *= 1.0 + lambda;
    const Eigen::Matrix<double, 5, 1> step = Ad.ldlt().solve(-g);
    Eigen::Matrix<double, 5, 1> cand = th + step;
    cand[4] = std::clamp(cand[4], 0.05, 10.0);
    Eigen::VectorXd rc;
    residuals(cand, rc, nullptr);
    if (rc.squaredNorm() < cost) {
      th = cand;
      const double gain = cost - rc.squaredNorm();
      cost = rc.squaredNorm();
      residuals(th, r, &J);
      lambda = std::max(lambda * 0.3, 1e-9);
      if (step.norm() < 1e-9 || gain < 1e-14 * (1 + cost)) break;
    } else {
      lambda *= 10;
      if (lambda > 1e8) break;
    }
  }
  out.e = th[3];
  out.step = th[1];
  out.blur = th[4];
  if (!(std::abs(out.e - x0) < 3.0)) {
    out.why = "the fit moved " + std::to_string(out.e - x0) + " px from the edge";
    return out;
  }
  const Eigen::Matrix<double, 5, 5> A = J.transpose() * J;
  const double var = cost / std::max(1, m - 5);
  const Eigen::Matrix<double, 5, 5> cov = A.inverse() * var;
  out.sigma = std::sqrt(std::max(cov(3, 3), 0.0));
  if (!std::isfinite(out.sigma)) {
    out.why = "its fit is singular";
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace

Expected<LineMeasurement> measure_line(const cv::Mat& capture, const Pattern& pattern, const EdgeDetectionOptions& o) {
  if (Status s = o.check(); !s) return s.error();
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  auto fs_or = image_full_scale(capture, o.bit_depth, "line-scan capture");
  if (!fs_or) return fs_or.error();
  const double fs = *fs_or;
  const int L = capture.rows, N = capture.cols;
  const int n = pattern.num_triangles, num_edges = pattern.num_lines();
  if (N < 32)
    return Error(ErrorCode::kInvalidArgument, "line-scan capture: " + std::to_string(N) +
                                                  " pixels per line is too few (rows are lines, columns sensor pixels)");

  const int saturated = cv::countNonZero(capture >= fs);
  const double sat_fraction = static_cast<double>(saturated) / (static_cast<double>(L) * N);
  if (sat_fraction > o.max_saturated_fraction)
    return Error(ErrorCode::kInvalidArgument, "capture saturated (" + fixed_decimals(100 * sat_fraction, 1) +
                                                  "% of pixels at full scale): reduce exposure, gain or light");

  LineMeasurement out;
  out.lines = L;
  cv::Mat mean;
  cv::reduce(capture, mean, 0, cv::REDUCE_AVG, CV_64F);
  out.profile.assign(mean.ptr<double>(0), mean.ptr<double>(0) + N);
  const std::vector<double>& p = out.profile;

  // Per-line noise: line-to-line differences cancel the scene exactly (up to 8 pairs of lines
  // are plenty for a robust figure); a single line falls back on second differences (edges are
  // rare, so the MAD ignores them).
  std::vector<double> d;
  auto at = [&](int l, int i) {
    return capture.depth() == CV_8U ? static_cast<double>(capture.at<uint8_t>(l, i)) : static_cast<double>(capture.at<uint16_t>(l, i));
  };
  if (L >= 2) {
    const int pairs = std::min(L - 1, 8), stride = (L - 1) / pairs;
    d.reserve(static_cast<size_t>(pairs) * N);
    for (int k = 0; k < pairs; ++k)
      for (int i = 0; i < N; ++i) d.push_back((at(k * stride, i) - at(k * stride + 1, i)) / std::sqrt(2.0));
  } else {
    for (int i = 1; i + 1 < N; ++i) d.push_back((p[i - 1] - 2 * p[i] + p[i + 1]) / std::sqrt(6.0));
  }
  out.line_noise_dn = robust_sigma(d);

  out.white_dn = percentile(p, 0.98);
  out.black_dn = percentile(p, 0.02);
  if (out.white_dn < o.min_white_level * fs) {
    // 12-bit data in a 16-bit container look dark against 16 bits: say so rather than ask for light.
    const std::string hint = significant_bits_hint(capture, o.bit_depth, out.white_dn);
    // Well exposed against the bits the values fit in: more light would be wrong advice.
    const int likely = likely_significant_bits(capture, o.bit_depth);
    const bool fewer_bits = likely > 0 && out.white_dn >= 0.5 * ((1 << likely) - 1);
    return Error(ErrorCode::kInvalidArgument, "too dark: the paper is at " + fixed_decimals(100 * out.white_dn / fs, 1) + "% of full scale" +
                                                  (fewer_bits       ? ", " + hint
                                                   : hint.empty() ? "; increase exposure, gain or light"
                                                                  : "; increase exposure, gain or light -- " + hint));
  }
  const double contrast = out.white_dn - out.black_dn;
  if (contrast < o.min_contrast * fs)
    return Error(ErrorCode::kNotFound, "no pattern in the capture: black-white contrast is " + fixed_decimals(100 * contrast / fs, 1) +
                                           "% of full scale (out of focus, or the view plane misses the pattern)");

  // Dark / bright runs with hysteresis around the mid level; the edges are then located by fits.
  const double mid = 0.5 * (out.white_dn + out.black_dn), hyst = 0.1 * contrast;
  std::vector<Run> runs;
  bool dark = p[0] < mid;
  int start = 0;
  for (int i = 1; i < N; ++i) {
    const bool flip = dark ? p[i] > mid + hyst : p[i] < mid - hyst;
    if (!flip) continue;
    // The run ends where the profile last crossed the mid level.
    int cross = i;
    while (cross > start + 1 && (dark ? p[cross - 1] > mid : p[cross - 1] < mid)) --cross;
    runs.push_back({dark, start, cross});
    start = cross;
    dark = !dark;
  }
  runs.push_back({dark, start, N});

  // Dark runs with paper on both sides: the triangles, and maybe markers or printed text.
  std::vector<size_t> bounded;
  for (size_t r = 1; r + 1 < runs.size(); ++r)
    if (runs[r].dark) bounded.push_back(r);
  for (size_t r = 0; r < runs.size(); r += runs.size() - 1) {
    if (runs[r].dark && runs.size() > 1)
      out.rejected.push_back("dark run at v " + std::to_string(runs[r].begin) + ".." + std::to_string(runs[r].end) +
                             " touches the end of the line (background or sheet border)");
    if (runs.size() == 1) break;
  }
  if (static_cast<int>(bounded.size()) < n)
    return Error(ErrorCode::kNotFound,
                 "cut misses feature lines: " + std::to_string(bounded.size()) + " dark triangle segment(s) on white found, " +
                     std::to_string(n) + " expected (" + std::to_string(2 * bounded.size()) + " of " +
                     std::to_string(num_edges) + " edges); show the pattern so that the view plane crosses all triangles");

  // The n triangles repeat with a nearly constant period; find the one window of n dark runs that does.
  std::vector<size_t> windows;
  for (size_t w0 = 0; w0 + n <= bounded.size(); ++w0) {
    bool regular = true;
    std::vector<double> period;
    for (int k = 1; k < n; ++k) period.push_back(runs[bounded[w0 + k]].begin - runs[bounded[w0 + k - 1]].begin);
    const double pmin = *std::min_element(period.begin(), period.end());
    const double pmax = *std::max_element(period.begin(), period.end());
    if (pmax > 1.5 * pmin) regular = false;
    for (int k = 0; k < n && regular; ++k)
      if (runs[bounded[w0 + k]].end - runs[bounded[w0 + k]].begin > 1.2 * pmax) regular = false;
    if (regular) windows.push_back(w0);
  }
  if (windows.empty())
    return Error(ErrorCode::kNotFound, "layout does not match pattern: " + std::to_string(bounded.size()) +
                                           " dark segments, but no " + std::to_string(n) +
                                           " of them repeat like the triangles (cut hits a marker, text or other objects)");
  if (windows.size() > 1)
    return Error(ErrorCode::kNotFound, "ambiguous capture: " + std::to_string(windows.size()) +
                                           " groups of dark segments look like the triangles; keep other dark objects out of the view plane");
  const size_t w0 = windows[0];
  const Run& first = runs[bounded[w0]];
  const Run& last = runs[bounded[w0 + n - 1]];
  const double period = (last.begin - first.begin) / std::max(1.0, n - 1.0);
  for (size_t b = 0; b < bounded.size(); ++b) {
    if (b >= w0 && b < w0 + n) continue;
    const Run& r = runs[bounded[b]];
    const double gap = b < w0 ? first.begin - r.end : r.begin - last.end;
    if (gap < 0.6 * period)
      return Error(ErrorCode::kInvalidArgument, "cut hits a marker: dark segment at v " + std::to_string(r.begin) + ".." +
                                                    std::to_string(r.end) + " next to the triangles; move the pattern so that the "
                                                    "view plane crosses the triangles between the markers");
    out.rejected.push_back("dark segment at v " + std::to_string(r.begin) + ".." + std::to_string(r.end) +
                           " beside the pattern (printed text or another object), ignored");
  }

  // 2n transitions in increasing v, then fitted.
  std::vector<double> x0;
  for (int k = 0; k < n; ++k) {
    const Run& r = runs[bounded[w0 + k]];
    x0.push_back(r.begin - 0.5);
    x0.push_back(r.end - 0.5);
  }
  std::vector<EdgeObservation> found(num_edges);
  for (int j = 0; j < num_edges; ++j) {
    const double prev = j > 0 ? x0[j - 1] : -1e9, next = j + 1 < num_edges ? x0[j + 1] : 1e9;
    int lo = static_cast<int>(std::ceil(std::max(x0[j] - o.fit_half_width_px, 0.5 * (prev + x0[j]) + 0.5)));
    int hi = static_cast<int>(std::floor(std::min(x0[j] + o.fit_half_width_px, 0.5 * (next + x0[j]) - 0.5)));
    lo = std::max(lo, 0);
    hi = std::min(hi, N - 1);
    const EdgeFit fit = fit_edge(p, lo, hi, x0[j]);
    const int line = o.order == EdgeOrder::kL1AtLowV ? j + 1 : num_edges - j;
    if (!fit.ok)
      return Error(ErrorCode::kDegenerate, "edge P" + std::to_string(line) + " at v " + fixed_decimals(x0[j], 1) + ": " + fit.why +
                                               "; keep the view plane away from the triangle tips");
    const bool falling = j % 2 == 0;
    if ((falling ? -fit.step : fit.step) < o.min_edge_step * contrast)
      return Error(ErrorCode::kDegenerate, "edge P" + std::to_string(line) + " at v " + fixed_decimals(x0[j], 1) + ": step " +
                                               fixed_decimals(fit.step, 1) + " DN is too small against the contrast " + fixed_decimals(contrast, 1) + " DN");
    found[j] = {line, fit.e, fit.sigma};
  }
  if (o.order == EdgeOrder::kL1AtHighV) std::reverse(found.begin(), found.end());
  out.edges = std::move(found);
  return out;
}

}  // namespace lscal
