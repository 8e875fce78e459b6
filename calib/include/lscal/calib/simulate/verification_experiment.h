// Monte-Carlo trials of `lscal verify` and `lscal diff` on a simulated rig (docs/method.md,
// "Verification"): each trial calibrates the rig from poses M1..M8 (the stored calibration, with
// its covariance), then verifies it with three new poses (M2, M5, M9, new noise) of the rig as it
// was and of the rig perturbed (f, v0, line_from_frame rotated), and compares it with a second,
// independent calibration of the unchanged rig. The detections are either simulated (exact
// projections plus Gaussian noise of the stated sigma) or rendered: both cameras' images rendered
// (render.h) and measured by lscal's own detectors, with their stated noise.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/calibration_diff.h"
#include "lscal/calib/estimate/verification.h"
#include "lscal/calib/simulate/simulation.h"

namespace lscal {

// "none"; "f" (relative: 5e-4 is +0.05 %); "v0" (px); "rotation" (deg, line_from_frame rotated
// about the line camera's `axis`: 0 X (normal of the view plane), 1 Y (along the sensor), 2 Z).
struct RigPerturbation {
  std::string kind = "none";
  double amount = 0.0;
  int axis = 1;
  std::string label() const;
  std::string parameter() const;  // the rig parameter it moves ("f", "v0", "r1".."r3"; "" for none)
};
SimulatedRig perturbed_rig(const SimulatedRig& rig, const RigPerturbation& perturbation);

struct VerificationTrialOptions {
  bool rendered = false;  // render and measure the images instead of simulating the detections
  NoiseModel noise{0.1, 0.05, 1e-4};  // simulated detections (marker, edge sigma in px)
  double alpha = 0.01;
  bool diff = true;  // also compare two independent calibrations (a second reference per trial)
  // Trials that also verify the perturbed rigs (the first ones); -1: all. The clean rig is verified
  // in every trial (the false-alarm rate needs the most trials; rendered trials are slow).
  int perturbed_trials = -1;
};

// The stored calibration: the rig calibrated (MLE, its own distortion model) from M1..M8.
Expected<ReferenceCalibration> verification_reference(const SimulatedRig& rig, uint64_t seed,
                                                      const VerificationTrialOptions& options = {});
// The new poses of a verification: M2, M5, M9.
CalibrationInput verification_poses(const SimulatedRig& rig, uint64_t seed, const VerificationTrialOptions& options = {});

struct VerificationTrialRow {
  std::string perturbation;  // RigPerturbation::label(), or "diff of two calibrations"
  int trials = 0;
  int failures = 0;   // a calibration or verification that did not run
  int positives = 0;  // verdict recalibrate (diff: a significant difference)
  int cannot_test = 0;
  double rate = 0.0;  // positives / (trials - failures)
  double rate_low = 0.0, rate_high = 0.0;  // Wilson 95 % interval
  std::string most_named;  // the parameter verify named most often, and how often
  int most_named_count = 0;
  // Detections that named the perturbed parameter as the one that moved, or among those that
  // explain it nearly as well (correlated parameters, e.g. v0 and a turn within the view plane).
  int named_true = 0;
};

using TrialProgressFn = std::function<void(int done, int total)>;

// The perturbations of issue 15: none, f +0.05 %, v0 +1 px, rotation 0.01 deg and 0.1 deg about the
// line camera's Y axis, plus 0.1 deg about X and Z.
std::vector<RigPerturbation> standard_perturbations();
// The ones the issue's table asks for: none, f +0.05 %, v0 +1 px, 0.01 deg and 0.1 deg about Y.
std::vector<RigPerturbation> issue_perturbations();

Expected<std::vector<VerificationTrialRow>> run_verification_trials(const SimulatedRig& rig,
                                                                    const std::vector<RigPerturbation>& perturbations, int trials,
                                                                    uint64_t seed, const VerificationTrialOptions& options = {},
                                                                    const TrialProgressFn& progress = {});

std::string verification_csv_header();
std::string to_csv(const VerificationTrialRow& row);

}  // namespace lscal
