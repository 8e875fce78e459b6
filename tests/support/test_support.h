// Shared helpers for lscal tests: the paper's simulated rig and comparisons against truth.
#pragma once

#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/simulate/simulation.h"

namespace lscal::testing {

// The paper's rig (paper_rig()) with its line camera free of distortion.
SimulatedRig paper_rig_without_distortion();

// Observations of the paper's rig for poses M_j (1-based), with the given noise and seed
// (seed 0: noise-free).
CalibrationInput paper_input(const SimulatedRig& rig, const std::vector<int>& poses, const NoiseModel& noise,
                             uint64_t seed);

// |a - b| <= tol * max(|b|, scale): relative where the value is large, absolute at `scale` near 0.
::testing::AssertionResult near_relative(double a, double b, double tol, double scale);

// Runs a shell command with stderr merged into stdout: its exit status (-1 if it did not exit)
// and everything it printed.
std::pair<int, std::string> run_command(const std::string& command);

// Compares f, v0, k and line_from_frame of `got` with `truth`.
void expect_camera_near(const LineScanCamera& got, const LineScanCamera& truth, double tol);

}  // namespace lscal::testing
