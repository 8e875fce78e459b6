#include "lscal/calib/estimate/view_rejection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <map>

#include "core/strprintf.h"

#include "lscal/calib/estimate/correspondences.h"
#include "lscal/calib/estimate/model_selection.h"

namespace lscal {

Status ViewRejectionOptions::check() const {
  if (!(alpha > 0 && alpha < 0.5)) return Error(ErrorCode::kInvalidArgument, "rejection.alpha: must be in (0, 0.5)");
  if (!(robust_loss_scale > 0)) return Error(ErrorCode::kInvalidArgument, "rejection.robust_loss_scale: must be positive");
  if (min_views < 2) return Error(ErrorCode::kInvalidArgument, "rejection.min_views: must be at least 2");
  if (!(max_rejected_fraction >= 0 && max_rejected_fraction < 1))
    return Error(ErrorCode::kInvalidArgument, "rejection.max_rejected_fraction: must be in [0, 1)");
  return Status::ok();
}

double chi_square_quantile_upper(double p, int dof) {
  double lo = 0.0, hi = std::max(10.0, 4.0 * dof);
  while (chi_square_survival(hi, dof) > p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-9 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi_square_survival(mid, dof) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

CalibrationInput subset(const CalibrationInput& input, const std::vector<std::string>& ids) {
  CalibrationInput out = input;
  out.views.clear();
  for (const auto& v : input.views)
    if (std::find(ids.begin(), ids.end(), v.id) != ids.end()) out.views.push_back(v);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Whitened squares of each edge (chi-square 1) and each marker (chi-square 2) of view i of `result`.
struct ViewSquares {
  std::vector<double> edges, markers;
};
ViewSquares view_squares(const ViewObservations& v, const ViewResiduals& r) {
  ViewSquares s;
  for (size_t k = 0; k < r.edge_px.size(); ++k) s.edges.push_back(std::pow(r.edge_px[k] / v.edges[k].sigma, 2));
  for (size_t k = 0; k < r.marker_px.size(); ++k) s.markers.push_back(r.marker_px[k].dot(v.markers[k].covariance.inverse() * r.marker_px[k]));
  return s;
}

// Robust variance factors of the groups at `result`: median whitened square over its expectation
// (chi-square 1: 0.4549; chi-square 2: 2 ln 2), never below 1.
VarianceFactors robust_noise(const CalibrationInput& input, const CalibrationResult& result) {
  std::vector<double> e, m;
  for (size_t i = 0; i < result.views.size(); ++i) {
    const ViewSquares s = view_squares(input.views[i], result.views[i]);
    e.insert(e.end(), s.edges.begin(), s.edges.end());
    m.insert(m.end(), s.markers.begin(), s.markers.end());
  }
  VarianceFactors f;
  f.edges = std::max(1.0, median(e) / 0.454936);
  f.markers = std::max(1.0, median(m) / 1.386294);
  return f;
}

// The F distribution's upper quantile: x with f_distribution_survival(x, d1, d2) = p.
double f_quantile_upper(double p, double d1, double d2) {
  double lo = 0.0, hi = 10.0;
  while (f_distribution_survival(hi, d1, d2) > p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-9 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f_distribution_survival(mid, d1, d2) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Per-view tests of `result` (views in result order). Each view is tested against the noise of
// the *other* views (externally studentised): each group's variance factor is the mean whitened
// square of the other views' residuals of that group over their share of the degrees of freedom,
// never below 1. A bad view thus cannot hide behind its own residuals, and a detector that
// understates its noise rejects nothing by that alone.
//
// The tails, too, are the other views': a view's chi-square is a sum of n whitened squares, whose
// variance is 2n only for Gaussian errors. Edge positions quantised by supersampling, or stated
// sigmas that are themselves noisy estimates, give whitened squares of larger relative variance
// (heavier tails). Each group's tail factor is the other views' relative variance of their
// squares over the Gaussian's (a chi-square-1 square: 2; a chi-square-2 marker: 1), never below 1,
// at most kMaxTailFactor; the view's chi-square is then taken as c chi-square(n / c) (the same mean
// and variance, c the residual-weighted tail factor of the view's groups) and tested at the
// 1 - alpha quantile of F(n / c, others' dof) times n. Gaussian errors give c ~ 1: the test as before.
constexpr double kMaxTailFactor = 4.0;

struct GroupMoments {
  double sum = 0, sum_sq = 0;
  int items = 0;
  void add(double x) { sum += x, sum_sq += x * x, ++items; }
  void remove(const GroupMoments& o) { sum -= o.sum, sum_sq -= o.sum_sq, items -= o.items; }
  // Relative variance of the items over `gaussian` (its value for Gaussian errors), within [1, max].
  double tail_factor(double gaussian) const {
    if (items < 10 || !(sum > 0)) return 1.0;
    const double mean = sum / items, relative_variance = (sum_sq / items) / (mean * mean) - 1.0;
    return std::clamp(relative_variance / gaussian, 1.0, kMaxTailFactor);
  }
};

std::vector<ViewTest> test_views(const CalibrationInput& input, const CalibrationResult& result, double alpha,
                                 std::vector<VarianceFactors>* noise) {
  std::vector<ViewSquares> squares;
  std::vector<GroupMoments> view_e, view_m;
  GroupMoments all_e, all_m;
  for (size_t i = 0; i < result.views.size(); ++i) {
    squares.push_back(view_squares(input.views[i], result.views[i]));
    view_e.emplace_back(), view_m.emplace_back();
    for (double x : squares.back().edges) view_e.back().add(x), all_e.add(x);
    for (double x : squares.back().markers) view_m.back().add(x), all_m.add(x);
  }
  const int count_e = all_e.items, count_m = 2 * all_m.items;
  const double share = count_e + count_m > 0 ? std::clamp(static_cast<double>(result.degrees_of_freedom) / (count_e + count_m), 0.05, 1.0) : 1.0;
  std::vector<ViewTest> tests;
  noise->clear();
  for (size_t i = 0; i < result.views.size(); ++i) {
    GroupMoments others_e = all_e, others_m = all_m;
    others_e.remove(view_e[i]);
    others_m.remove(view_m[i]);
    const double ve = view_e[i].sum, vm = view_m[i].sum;
    const int ne = view_e[i].items, nm = 2 * view_m[i].items;
    VarianceFactors f;
    if (others_e.items > 0) f.edges = std::max(1.0, others_e.sum / (share * others_e.items));
    if (others_m.items > 0) f.markers = std::max(1.0, others_m.sum / (share * 2 * others_m.items));
    ViewTest t;
    t.view_id = result.views[i].view_id;
    t.chi2 = ve / f.edges + vm / f.markers;
    t.residuals = ne + nm;
    const double others = std::max(1.0, share * (count_e + count_m - t.residuals));
    t.tail_factor = t.residuals > 0 ? (ne * others_e.tail_factor(2.0) + nm * others_m.tail_factor(1.0)) / t.residuals : 1.0;
    t.threshold = t.residuals * f_quantile_upper(alpha, std::max(1.0, t.residuals / t.tail_factor), others);
    t.rejected = t.chi2 > t.threshold;
    tests.push_back(t);
    noise->push_back(f);
  }
  return tests;
}

std::string residual_reason(const ViewTest& t, const ViewResiduals& r, double alpha, const VarianceFactors& noise) {
  std::string scale;
  if (noise.edges > 1.0 || noise.markers > 1.0)
    scale = detail::strprintf(", stated noise scaled by %.2f (edges) and %.2f (markers) as the other views' residuals show",
                              std::sqrt(noise.edges), std::sqrt(noise.markers));
  const std::string tails =
      t.tail_factor > 1.005 ? detail::strprintf(", tails %.2fx as heavy as Gaussian errors' as the other views' residuals show", t.tail_factor) : "";
  return detail::strprintf("chi-square %.1f over %d residuals exceeds the threshold %.1f", t.chi2, t.residuals, t.threshold) +
         detail::strprintf(" (%.4g%% level", 100.0 * (1.0 - alpha)) + scale + tails +
         detail::strprintf("); edge RMS %.3f px, marker RMS %.3f px: the detections of this pose disagree with the others "
                "(mis-detected edge or marker, or the pattern moved between the two exposures)",
                r.edge_rms, r.marker_rms);
}

const LineDistortion kNested[] = {LineDistortion::kNone, LineDistortion::kK1, LineDistortion::kK1K2, LineDistortion::kK0K1K2,
                                  LineDistortion::kK0K1K2K3};

}  // namespace

double f_distribution_quantile_upper(double p, double d1, double d2) { return f_quantile_upper(p, d1, d2); }

Expected<RobustCalibration> calibrate_rejecting_bad_views(const CalibrationInput& input,
                                                          const CalibrationOptions& options,
                                                          const ViewRejectionOptions& rejection) {
  if (Status s = options.check(); !s) return s.error();
  if (Status s = rejection.check(); !s) return s.error();
  if (Status s = input.check(); !s) return s.error();
  RobustCalibration out;
  const int max_rejections =
      static_cast<int>(std::floor(rejection.max_rejected_fraction * static_cast<double>(input.views.size())));

  // (1) Views that cannot be used at all.
  for (const auto& v : input.views) {
    auto c = build_view_correspondence(input.pattern, input.frame_camera, v, options.correspondence);
    if (c) {
      out.accepted.push_back(v.id);
    } else {
      out.rejected.push_back({v.id, "correspondence", "cannot be used: " + c.error().message, 0.0, 0, 0.0});
    }
  }
  if (static_cast<int>(out.accepted.size()) < 2)
    return Error(ErrorCode::kDegenerate, "only " + std::to_string(out.accepted.size()) + " of " +
                                             std::to_string(input.views.size()) +
                                             " poses are usable; the calibration needs at least 2 (better 5 or more)" +
                                             (out.rejected.empty() ? "" : "; first problem: " + out.rejected[0].view_id + ": " + out.rejected[0].reason));

  // (2) The robust fit's distortion model: the most general nested one the views determine (the
  // largest first; a smaller one only where it is not determined).
  CalibrationOptions robust = options;
  robust.estimator = Estimator::kMle;
  robust.select_distortion = false;
  robust.estimate_noise = false;  // the robust fit scales the noise itself, see (3)
  robust.mle.loss = rejection.robust_loss;
  robust.mle.loss_scale = rejection.robust_loss_scale;
  robust.mle.compute_covariance = false;
  {
    const CalibrationInput in = subset(input, out.accepted);
    for (int rank = 4; rank >= 0; --rank) {
      const LineDistortion model = kNested[rank];
      if (num_free_coefficients(model) > num_free_coefficients(rejection.largest_distortion)) continue;
      out.rejection_distortion = model;
      CalibrationOptions o = robust;
      o.mle.distortion = model;
      o.mle.compute_covariance = true;
      auto fit = calibrate(in, o);
      if (fit && fit->success && fit->parameters.valid) break;
    }
    robust.mle.distortion = out.rejection_distortion;
  }

  // (3) Robust fit with scaled noise, test, drop the worst, repeat.
  std::map<std::string, ViewTest> last_test;
  int residual_rejections = 0;
  while (true) {
    const CalibrationInput in = subset(input, out.accepted);
    robust.mle.noise = VarianceFactors{};
    auto fit = calibrate(in, robust);
    if (!fit) return fit.error().with_context("robust fit for bad-view rejection");
    VarianceFactors noise = robust_noise(in, *fit);
    // Once more with the noise scaled, so that the robust loss works in honest units.
    robust.mle.noise = noise;
    auto refit = refine_mle(in, fit->state, robust.mle);
    if (refit) {
      fit = std::move(refit);
      const VarianceFactors again = robust_noise(in, *fit);
      noise.edges = std::max(noise.edges, again.edges);
      noise.markers = std::max(noise.markers, again.markers);
    }
    out.rejection_noise = noise;
    std::vector<VarianceFactors> view_noise;
    std::vector<ViewTest> tests = test_views(in, *fit, rejection.alpha, &view_noise);
    for (const auto& t : tests) last_test[t.view_id] = t;
    auto worst = std::max_element(tests.begin(), tests.end(),
                                  [](const ViewTest& a, const ViewTest& b) { return a.chi2 / a.threshold < b.chi2 / b.threshold; });
    if (worst == tests.end() || !worst->rejected) break;
    if (static_cast<int>(out.accepted.size()) - 1 < rejection.min_views || residual_rejections + 1 > max_rejections) break;
    const size_t wi = static_cast<size_t>(worst - tests.begin());
    out.rejected.push_back({worst->view_id, "residual", residual_reason(*worst, fit->views[wi], rejection.alpha, view_noise[wi]),
                            worst->chi2, worst->residuals, worst->threshold});
    out.accepted.erase(std::find(out.accepted.begin(), out.accepted.end(), worst->view_id));
    ++residual_rejections;
  }

  // (4) The requested estimator on the accepted views.
  const CalibrationInput in = subset(input, out.accepted);
  auto final_fit = calibrate(in, options);
  if (!final_fit) return final_fit.error();
  out.result = *final_fit;
  // Accepted views are re-tested against the final fit; one over its threshold that could not be dropped (min_views, rejection budget) shows as
  // chi2 > threshold with rejected = false.
  std::vector<VarianceFactors> final_noise;
  for (const auto& t : test_views(in, out.result, rejection.alpha, &final_noise)) last_test[t.view_id] = t;
  for (const auto& v : input.views) {
    auto it = last_test.find(v.id);
    if (it == last_test.end()) continue;
    ViewTest t = it->second;
    t.rejected = std::any_of(out.rejected.begin(), out.rejected.end(), [&](const RejectedView& r) { return r.view_id == v.id; });
    out.tests.push_back(t);
  }
  return out;
}

}  // namespace lscal
