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

#include <chrono>
#include <cstdio>
#include <limits>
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
  std::vector<int> all;
  for (int j = 1; j <= 10; ++j) all.push_back(j);
  // Targets: M1..M10's figures times the strictness (range(1) percent).
  Reached paper = reached_at_truth(rig, paper_poses(rig.pattern, all));
  const double strict = static_cast<double>(state.range(1)) / 100.0;
  paper.f *= strict, paper.v0 *= strict, paper.worst_mm *= strict;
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

}  // namespace

BENCHMARK_MAIN();
