// Guidance benchmark: does a session that follows advise_next_pose() reach, with at most six
// poses, the sigma(f) and sigma(v0) that the paper's ten poses M1..M10 reach?
//
// Setting (issue 4): the paper's rig (simulation.h paper_rig()), edge sigma 0.05 px, marker sigma
// 0.1 px, distortion not estimated (model selection's choice there: k is not observable). The
// reference is the Cramer-Rao bound of M1..M10 at the true state. The advised session starts from
// M1; until it has 3 poses the advice is evaluated at a nominal rig (f +3 %, v0 +15 px, line_from_frame
// 5 mm off) and PnP poses, then at the MLE estimate from the simulated noisy observations. The
// simulated operator follows each suggestion with an error (tilt +-3 deg, distance +-2 cm). The
// figures reported are the bound at the true state of the poses actually shown.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>

#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/measure/pose_estimation.h"
#include "lscal/calib/simulate/simulation.h"
#include "lscal/calib/estimate/uncertainty.h"
#include "lscal/calib/estimate/view_plane_accuracy.h"

namespace {

using namespace lscal;

constexpr double kEdgeSigma = 0.05;
constexpr double kMarkerSigma = 0.1;
constexpr int kMaxPoses = 10;

struct Outcome {
  double ref_f = 0, ref_v0 = 0;    // M1..M10
  int poses = 0;                   // advised session
  double f = 0, v0 = 0;            // its bound at the truth
  bool reached = false;
  double seconds_per_advice = 0;
};

Expected<double> bound(const SimulatedRig& rig, const std::vector<Rigid3d>& poses, double* sv0) {
  auto structure = simulate_observations(rig, poses, {kMarkerSigma, kEdgeSigma, 1e-4}, nullptr);
  if (!structure) return structure.error();
  CalibrationState truth = true_state(rig, poses);
  truth.camera.intrinsics.distortion = LineDistortion::kNone;
  truth.camera.intrinsics.k = {};
  MleOptions mle;
  auto c = cramer_rao_bound(*structure, truth, mle);
  if (!c) return c.error();
  *sv0 = c->stddev("v0");
  return c->stddev("f");
}

// The line camera the guidance starts from before anything is calibrated: the rig's nominal
// design, a few per cent and pixels off the truth, without distortion.
LineScanCamera nominal_camera(const SimulatedRig& rig) {
  LineScanCamera nominal = rig.line_camera;
  nominal.intrinsics.f *= 1.03;
  nominal.intrinsics.v0 += 15.0;
  nominal.intrinsics.distortion = LineDistortion::kNone;
  nominal.intrinsics.k = {};
  nominal.line_from_frame.translation += Eigen::Vector3d(0.005, 0.005, 0.0);
  return nominal;
}

// What the guidance knows after the poses of `input`: a calibration once three are in, else the
// nominal camera with each pattern pose from its markers (PnP).
CalibrationState current_estimate(const SimulatedRig& rig, const LineScanCamera& nominal, const CalibrationInput& input) {
  if (input.views.size() >= 3) {
    CalibrationOptions co;
    co.select_distortion = false;
    co.mle.compute_covariance = false;
    if (auto r = calibrate(input, co)) return r->state;
  }
  CalibrationState current;
  current.frame_camera = rig.frame_camera;
  current.camera = nominal;
  for (const auto& v : input.views)
    current.frame_from_pattern.push_back(estimate_pattern_pose(rig.frame_camera, rig.pattern, v.markers)->frame_from_pattern);
  return current;
}

Outcome run(uint64_t seed) {
  Outcome out;
  const SimulatedRig rig = paper_rig();
  std::vector<int> all;
  for (int j = 1; j <= 10; ++j) all.push_back(j);
  out.ref_f = *bound(rig, paper_poses(rig.pattern, all), &out.ref_v0);

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  GuidanceOptions options;
  options.target_f_relative = out.ref_f / rig.line_camera.intrinsics.f;
  options.target_v0_px = out.ref_v0;

  const LineScanCamera nominal = nominal_camera(rig);

  std::vector<Rigid3d> shown = {paper_pose(rig.pattern, 1)};
  double advice_seconds = 0;
  int advice_calls = 0;
  while (static_cast<int>(shown.size()) < kMaxPoses) {
    auto input = simulate_observations(rig, shown, {kMarkerSigma, kEdgeSigma, 1e-4}, &rng);
    if (!input) break;
    const CalibrationState current = current_estimate(rig, nominal, *input);
    const auto t0 = std::chrono::steady_clock::now();
    auto g = advise_next_pose(*input, current, options);
    advice_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++advice_calls;
    if (!g || g->enough || !g->next) break;
    const PoseSuggestion& s = *g->next;
    shown.push_back(candidate_pose(rig.line_camera, rig.pattern, s.distance_m + 0.02 * gauss(rng),
                                   s.tilt_deg + 3.0 * gauss(rng), s.turn_deg + 3.0 * gauss(rng), s.cut_position,
                                   s.sensor_position));
    double sv0 = 0;
    auto sf = bound(rig, shown, &sv0);
    if (sf && *sf <= out.ref_f && sv0 <= out.ref_v0) break;  // reached; the operator would be told "enough"
  }
  out.poses = static_cast<int>(shown.size());
  out.f = *bound(rig, shown, &out.v0);
  out.reached = out.f <= out.ref_f && out.v0 <= out.ref_v0;
  out.seconds_per_advice = advice_calls ? advice_seconds / advice_calls : 0;
  return out;
}

void BM_GuidedSessionVersusPaperPoses(benchmark::State& state) {
  Outcome o;
  for (auto _ : state) o = run(static_cast<uint64_t>(state.range(0)));
  state.counters["paper_poses"] = 10;
  state.counters["paper_sigma_f_px"] = o.ref_f;
  state.counters["paper_sigma_v0_px"] = o.ref_v0;
  state.counters["guided_poses"] = o.poses;
  state.counters["guided_sigma_f_px"] = o.f;
  state.counters["guided_sigma_v0_px"] = o.v0;
  state.counters["reached"] = o.reached;
  state.counters["s_per_advice"] = o.seconds_per_advice;
  std::printf("seed %lld: paper M1..M10: 10 poses, sigma(f) = %.4f px, sigma(v0) = %.4f px | guided: %d poses, "
              "sigma(f) = %.4f px, sigma(v0) = %.4f px | %s | %.2f s per advice\n",
              static_cast<long long>(state.range(0)), o.ref_f, o.ref_v0, o.poses, o.f, o.v0,
              o.reached && o.poses <= 6 ? "reached with <= 6 poses" : "NOT reached with <= 6 poses", o.seconds_per_advice);
}
BENCHMARK(BM_GuidedSessionVersusPaperPoses)->Arg(1)->Arg(2)->Arg(3)->Iterations(1)->Unit(benchmark::kSecond);

// Issue 15: guidance to the user's accuracy in mm versus guidance to sigma targets of the same
// strictness. Both targets are what the paper's M1..M10 reach (Cramer-Rao bound at the truth): the
// worst position error on the view plane at 1 m along the whole sensor (mm mode), or sigma(f) and
// sigma(v0) (sigma mode, the default guidance). Each session starts from M1, follows the advice as
// above and stops when its own target is met by the bound at the truth of the poses shown
// (kMaxTargetPoses at most). Prints both sessions' pose counts and what each reached in both units.
constexpr int kMaxTargetPoses = 14;
constexpr double kWorkingDistanceM = 1.0;

struct Reached {
  double f = 0, v0 = 0, worst_mm = 0;
};

Reached reached_at_truth(const SimulatedRig& rig, const std::vector<Rigid3d>& poses) {
  Reached r;
  auto structure = simulate_observations(rig, poses, {kMarkerSigma, kEdgeSigma, 1e-4}, nullptr);
  CalibrationState truth = true_state(rig, poses);
  truth.camera.intrinsics.distortion = LineDistortion::kNone;
  truth.camera.intrinsics.k = {};
  auto c = structure ? cramer_rao_bound(*structure, truth, MleOptions{}) : Expected<ParameterCovariance>(Error(ErrorCode::kDegenerate, "no observations"));
  r.f = r.v0 = r.worst_mm = std::numeric_limits<double>::infinity();
  if (!c) return r;
  r.f = c->stddev("f"), r.v0 = c->stddev("v0");
  if (auto p = position_error_profile(truth.camera, *c, kWorkingDistanceM)) r.worst_mm = p->worst_mm;
  return r;
}

// The targets of a benchmark: what the paper's M1..M10 reach, times `strictness` (< 1 is stricter).
Reached paper_targets(const SimulatedRig& rig, double strictness) {
  std::vector<int> all;
  for (int j = 1; j <= 10; ++j) all.push_back(j);
  Reached r = reached_at_truth(rig, paper_poses(rig.pattern, all));
  r.f *= strictness, r.v0 *= strictness, r.worst_mm *= strictness;
  return r;
}

int guided_poses(const SimulatedRig& rig, const GuidanceOptions& options, const Reached& target, bool mm, uint64_t seed, Reached* at) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const LineScanCamera nominal = nominal_camera(rig);
  std::vector<Rigid3d> shown = {paper_pose(rig.pattern, 1)};
  auto met = [&](const Reached& r) { return mm ? r.worst_mm <= target.worst_mm : r.f <= target.f && r.v0 <= target.v0; };
  while (static_cast<int>(shown.size()) < kMaxTargetPoses) {
    if (shown.size() >= static_cast<size_t>(options.min_poses) && met(reached_at_truth(rig, shown))) break;
    auto input = simulate_observations(rig, shown, {kMarkerSigma, kEdgeSigma, 1e-4}, &rng);
    if (!input) break;
    const CalibrationState current = current_estimate(rig, nominal, *input);
    auto g = advise_next_pose(*input, current, options);
    if (!g || !g->next) break;
    const PoseSuggestion& s = *g->next;
    shown.push_back(candidate_pose(rig.line_camera, rig.pattern, s.distance_m + 0.02 * gauss(rng), s.tilt_deg + 3.0 * gauss(rng),
                                   s.turn_deg + 3.0 * gauss(rng), s.cut_position, s.sensor_position));
  }
  *at = reached_at_truth(rig, shown);
  return static_cast<int>(shown.size());
}

void BM_MillimetreTargetVersusSigmaTargets(benchmark::State& state) {
  const SimulatedRig rig = paper_rig();
  // Targets: M1..M10's figures times the strictness (range(1) percent).
  const Reached paper = paper_targets(rig, static_cast<double>(state.range(1)) / 100.0);
  GuidanceOptions sigma;
  sigma.target_f_relative = paper.f / rig.line_camera.intrinsics.f;
  sigma.target_v0_px = paper.v0;
  GuidanceOptions mm = sigma;
  mm.accuracy = AccuracyTarget{paper.worst_mm, kWorkingDistanceM};
  Reached by_sigma, by_mm;
  int n_sigma = 0, n_mm = 0;
  const uint64_t seed = static_cast<uint64_t>(state.range(0));
  for (auto _ : state) {
    n_sigma = guided_poses(rig, sigma, paper, false, seed, &by_sigma);
    n_mm = guided_poses(rig, mm, paper, true, seed, &by_mm);
  }
  state.counters["mm_poses"] = n_mm;
  state.counters["sigma_poses"] = n_sigma;
  std::printf("seed %lld, targets %lld %% of M1..M10's: %.4f mm worst at %.1f m, sigma(f) %.4f px, sigma(v0) %.4f px | mm guidance: %d poses "
              "(worst %.4f mm, sigma(f) %.4f, sigma(v0) %.4f)%s | sigma guidance: %d poses (worst %.4f mm, sigma(f) %.4f, sigma(v0) "
              "%.4f)%s\n",
              static_cast<long long>(seed), static_cast<long long>(state.range(1)), paper.worst_mm, kWorkingDistanceM, paper.f, paper.v0, n_mm, by_mm.worst_mm, by_mm.f, by_mm.v0,
              by_mm.worst_mm <= paper.worst_mm ? " reached" : " NOT reached", n_sigma, by_sigma.worst_mm, by_sigma.f, by_sigma.v0,
              by_sigma.f <= paper.f && by_sigma.v0 <= paper.v0 ? " reached" : " NOT reached");
}
BENCHMARK(BM_MillimetreTargetVersusSigmaTargets)
    ->ArgsProduct({{1, 2, 3}, {50, 30}})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// Issue 15, "fewer poses than a sigma(f) target of the same strictness": both guidances to the
// same mm accuracy. Per seed the session starts from one of the paper's poses (M1..M10 in turn) and
// follows the advice of one guidance for kTrajectoryPoses poses (its own "enough" switched off by a
// large min_poses, so the ranking of candidates is the guidance's own), recording after every pose
// the bound at the truth: sigma(f), sigma(v0) and the worst position error at 1 m. Targets are
// M1..M10's figures times the strictness (range(0) percent). Reported per strictness:
//  (a) the poses each guidance needs until the mm target is met at every sensor position (at least
//      min_poses): the sigma guidance ranks its candidates by the sigma targets;
//  (b) the sigma targets of the same strictness: M1..M10's sigma(f) and sigma(v0) times the strictness
//      times k*, the largest factor for which "sigma targets met" implies "mm target met" in every seed
//      of pass 1 (a target that, met alone, guarantees the mm target); pass 2 re-runs the sigma
//      guidance ranking by those targets, and counts the poses until it would say "enough".
constexpr int kTrajectoryPoses = 16;

struct Trajectory {
  std::vector<Reached> at;              // at[n - 1]: after n poses (at[0]: one pose, not determined)
  std::vector<double> sensor_position;  // of each advised pose
  std::vector<double> tilt_deg, distance_m;
  int rejected = 0;                     // hand-held poses the rig could not use (an edge or marker out of view)
};

// The simulated operator holds an advised pose with hand-held errors (sigma 2 cm, 3 deg, 3 deg).
// As on the rig, a pose the rig cannot use (an edge off the line sensor, a marker out of the frame
// image) is rejected and the operator tries the same advice again, up to kHoldAttempts times.
constexpr int kHoldAttempts = 10;

// Stops early once `stop` holds for the poses shown (their number, what they reach at the truth).
Trajectory trajectory(const SimulatedRig& rig, GuidanceOptions options, int start, uint64_t seed, int max_poses,
                      const std::function<bool(int, const Reached&)>& stop) {
  options.min_poses = 1000;  // never "enough": follow the ranking
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const LineScanCamera nominal = nominal_camera(rig);
  std::vector<Rigid3d> shown = {paper_pose(rig.pattern, start)};
  Trajectory t;
  t.at.push_back(reached_at_truth(rig, shown));
  while (static_cast<int>(shown.size()) < max_poses && !stop(static_cast<int>(shown.size()), t.at.back())) {
    auto input = simulate_observations(rig, shown, {kMarkerSigma, kEdgeSigma, 1e-4}, &rng);
    if (!input) break;
    const CalibrationState current = current_estimate(rig, nominal, *input);
    auto g = advise_next_pose(*input, current, options);
    if (!g || !g->next) {
      std::printf("  seed %llu (%s): no advice after %zu poses: %s\n", static_cast<unsigned long long>(seed),
                  options.accuracy.set() ? "mm" : "sigma", shown.size(), g ? g->summary.c_str() : g.error().message.c_str());
      break;
    }
    const PoseSuggestion& s = *g->next;
    std::optional<Rigid3d> held;
    for (int attempt = 0; attempt < kHoldAttempts && !held; ++attempt) {
      const Rigid3d pose = candidate_pose(rig.line_camera, rig.pattern, s.distance_m + 0.02 * gauss(rng), s.tilt_deg + 3.0 * gauss(rng),
                                          s.turn_deg + 3.0 * gauss(rng), s.cut_position, s.sensor_position);
      if (simulate_observations(rig, {pose}, {kMarkerSigma, kEdgeSigma, 1e-4}, nullptr)) held = pose;
      else ++t.rejected;
    }
    if (!held) {
      std::printf("  seed %llu (%s): the advice after %zu poses could not be held usable in %d attempts\n",
                  static_cast<unsigned long long>(seed), options.accuracy.set() ? "mm" : "sigma", shown.size(), kHoldAttempts);
      break;
    }
    t.sensor_position.push_back(s.sensor_position);
    t.tilt_deg.push_back(s.tilt_deg);
    t.distance_m.push_back(s.distance_m);
    shown.push_back(*held);
    t.at.push_back(reached_at_truth(rig, shown));
  }
  return t;
}

// The first pose count n >= min_n at which `met` holds, or kTrajectoryPoses + 1 (not reached,
// or the session ended without advice).
template <class Met>
int first_met(const Trajectory& t, int min_n, Met met) {
  for (int n = min_n; n <= static_cast<int>(t.at.size()); ++n)
    if (met(t.at[static_cast<size_t>(n - 1)])) return n;
  return kTrajectoryPoses + 1;
}

void BM_PosesToTheSameMillimetreAccuracy(benchmark::State& state) {
  const SimulatedRig rig = paper_rig();
  const Reached target = paper_targets(rig, static_cast<double>(state.range(0)) / 100.0);
  const int seeds = static_cast<int>(state.range(1));
  const uint64_t first_seed = static_cast<uint64_t>(state.range(2));
  GuidanceOptions sigma;
  sigma.target_f_relative = target.f / rig.line_camera.intrinsics.f;
  sigma.target_v0_px = target.v0;
  GuidanceOptions mm = sigma;
  mm.accuracy = AccuracyTarget{target.worst_mm, kWorkingDistanceM};
  const int min_n = sigma.min_poses;
  auto mm_met = [&](const Reached& r) { return r.worst_mm <= target.worst_mm; };
  auto mm_stop = [&](int n, const Reached& r) { return n >= min_n && mm_met(r); };
  std::vector<Trajectory> by_mm, by_sigma, by_sigma2;
  double k_star = std::numeric_limits<double>::infinity();
  for (auto _ : state) {
    for (int i = 0; i < seeds; ++i) {
      const uint64_t seed = first_seed + static_cast<uint64_t>(i);
      const int start = static_cast<int>((seed - 1) % 10) + 1;
      by_mm.push_back(trajectory(rig, mm, start, seed, kTrajectoryPoses, mm_stop));
      by_sigma.push_back(trajectory(rig, sigma, start, seed, kTrajectoryPoses, mm_stop));
      // k for this seed: sigma targets met before the mm target would stop too early.
      const Trajectory& t = by_sigma.back();
      const int n = first_met(t, min_n, mm_met);
      // A seed whose sigma session never reached the mm target bounds nothing here.
      if (n - 1 >= min_n && n <= static_cast<int>(t.at.size())) {
        const Reached& r = t.at[static_cast<size_t>(n - 2)];
        k_star = std::min(k_star, std::max(r.f / target.f, r.v0 / target.v0));
      }
      std::printf("  pass 1, seed %llu (start M%d): mm guidance %d poses, sigma guidance %d poses to the mm target\n",
                  static_cast<unsigned long long>(seed), start, first_met(by_mm.back(), min_n, mm_met), n);
      std::fflush(stdout);
    }
    if (!std::isfinite(k_star)) {
      std::printf("no sigma-guided session reached the mm target in %d poses: no sigma targets of the same strictness from "
                  "these sessions (pass 2 skipped; its columns show pass 1 against the sigma targets as given)\n", kTrajectoryPoses);
      k_star = 1.0;
      by_sigma2 = by_sigma;
      continue;
    }
    k_star *= 0.999;
    GuidanceOptions sigma2 = sigma;
    sigma2.target_f_relative *= k_star;
    sigma2.target_v0_px *= k_star;
    for (int i = 0; i < seeds; ++i) {
      const uint64_t seed = first_seed + static_cast<uint64_t>(i);
      by_sigma2.push_back(trajectory(rig, sigma2, static_cast<int>((seed - 1) % 10) + 1, seed, kTrajectoryPoses, [&](int n, const Reached& r) {
        return n >= min_n && r.f <= k_star * target.f && r.v0 <= k_star * target.v0;
      }));
    }
  }
  auto ends = [](const Trajectory& t) {
    int e = 0;
    for (double p : t.sensor_position) e += std::abs(p) > 0.2;
    return e;
  };
  std::printf("strictness %lld %%: mm target %.4f mm at %.1f m (every sensor position); sigma targets sigma(f) %.4f px, sigma(v0) %.4f px; "
              "k* = %.3f: sigma targets of the same strictness sigma(f) %.4f px, sigma(v0) %.4f px\n",
              static_cast<long long>(state.range(0)), target.worst_mm, kWorkingDistanceM, target.f, target.v0, k_star, k_star * target.f,
              k_star * target.v0);
  std::printf("seed start | mm: poses (sensor ends asked) | sigma to mm: poses (ends) | sigma k*: poses, worst mm there\n");
  double sum_mm = 0, sum_s = 0, sum_s2 = 0;
  int fewer = 0, same = 0, more = 0, fewer2 = 0, same2 = 0, more2 = 0, guaranteed = 0;
  for (int i = 0; i < seeds; ++i) {
    const size_t u = static_cast<size_t>(i);
    const int n_mm = first_met(by_mm[u], min_n, mm_met);
    const int n_s = first_met(by_sigma[u], min_n, mm_met);
    const int n_s2 = first_met(by_sigma2[u], min_n, [&](const Reached& r) { return r.f <= k_star * target.f && r.v0 <= k_star * target.v0; });
    const double w2 = n_s2 <= static_cast<int>(by_sigma2[u].at.size()) ? by_sigma2[u].at[static_cast<size_t>(n_s2 - 1)].worst_mm
                                                                          : std::numeric_limits<double>::infinity();
    guaranteed += w2 <= target.worst_mm;
    sum_mm += n_mm, sum_s += n_s, sum_s2 += n_s2;
    fewer += n_mm < n_s, same += n_mm == n_s, more += n_mm > n_s;
    fewer2 += n_mm < n_s2, same2 += n_mm == n_s2, more2 += n_mm > n_s2;
    // Sensor ends asked for among the first n - 1 advised poses.
    auto ends_upto = [](const Trajectory& t, int n) {
      Trajectory c = t;
      c.sensor_position.resize(std::min(c.sensor_position.size(), static_cast<size_t>(std::max(0, n - 1))));
      return c;
    };
    std::printf("%4llu %2d | %2d (%d) | %2d (%d) | %2d, %.4f mm\n", static_cast<unsigned long long>(first_seed + u),
                static_cast<int>((first_seed + u - 1) % 10) + 1, n_mm, ends(ends_upto(by_mm[u], n_mm)), n_s,
                ends(ends_upto(by_sigma[u], n_s)), n_s2, w2);
  }
  std::printf("mean poses to the mm target: mm guidance %.2f, sigma guidance %.2f (mm fewer/same/more in %d/%d/%d seeds); "
              "sigma targets k*: %.2f poses to 'enough' (mm fewer/same/more %d/%d/%d), mm target met there in %d of %d\n",
              sum_mm / seeds, sum_s / seeds, fewer, same, more, sum_s2 / seeds, fewer2, same2, more2, guaranteed, seeds);
  auto rejected = [](const std::vector<Trajectory>& ts) {
    int r = 0, held = 0;
    for (const Trajectory& t : ts) r += t.rejected, held += static_cast<int>(t.at.size()) - 1;
    return std::pair{r, held};
  };
  const auto [rej_mm, held_mm] = rejected(by_mm);
  const auto [rej_s, held_s] = rejected(by_sigma);
  std::printf("advised poses the simulated operator could not hold usable (rejected attempts / poses held): mm guidance %d / %d, "
              "sigma guidance %d / %d\n", rej_mm, held_mm, rej_s, held_s);
  state.counters["mm_mean_poses"] = sum_mm / seeds;
  state.counters["sigma_mean_poses"] = sum_s / seeds;
  state.counters["sigma_kstar_mean_poses"] = sum_s2 / seeds;
}
BENCHMARK(BM_PosesToTheSameMillimetreAccuracy)
    ->Args({50, 20, 1})
    ->Args({30, 20, 1})
    ->Args({30, 10, 11})  // seeds 11..20 alone (another process)
    ->Args({30, 8, 3})    // seeds 3..10 alone
    ->Args({50, 1, 3})    // one seed
    ->Args({50, 3, 1})    // a short run
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
