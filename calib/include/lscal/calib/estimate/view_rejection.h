// Finding and dropping bad views (a pose whose markers or edges were mis-detected, the pattern
// moved during the capture, ...), never silently: every rejected view is listed with its reason.
//
// Procedure: (1) views whose correspondences cannot be built (PnP or cross-ratio fails) are
// rejected at once; (2) a robust maximum-likelihood fit (Cauchy loss) over the rest, so that one
// bad view cannot drag the solution towards itself, with a line-scan distortion model adequate for
// any lens the data can show: the most general of the nested models (up to `largest_distortion`)
// that the views determine. A model poorer than the lens (no distortion where k1 = 0.08 bends the
// edges by 4 px at the sensor ends) would leave residuals that reject clean views. The robust
// loss works in units of each group's (edges, markers) robust noise scale, never below the stated
// noise. (3) Each view's chi-square is tested against the noise of the other views (externally
// studentised: each group's variance factor is the other views' mean whitened square over their
// share of the degrees of freedom, never below 1), at the 1 - alpha quantile of F(n / c, others'
// dof) times n for a view of n residuals, c the tail factor of the other views' residuals (their
// whitened squares' relative variance over a Gaussian's, >= 1: errors with heavier tails than
// Gaussian ones, as from edge positions quantised by supersampling, make a clean view's
// chi-square vary more); the worst offender is dropped and (2)-(3) repeat. A bad view
// cannot hide behind its own residuals, and a detector that understates its noise, or images whose
// errors depart from its model, reject nothing by that alone. (4) The requested estimator runs on
// the accepted views and the test is repeated on its residuals.
#pragma once

#include <string>
#include <vector>

#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/estimate/mle_refinement.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/observations.h"

namespace lscal {

struct ViewRejectionOptions {
  double alpha = 1e-4;            // probability of rejecting a good view in one test
  RobustLoss robust_loss = RobustLoss::kCauchy;
  double robust_loss_scale = 3.0;  // in sigmas
  int min_views = 3;              // never reject below this many accepted views
  double max_rejected_fraction = 0.34;
  LineDistortion largest_distortion = LineDistortion::kK0K1K2K3;  // for the robust fit, see (2)

  Status check() const;
};

struct ViewTest {
  std::string view_id;
  double chi2 = 0.0;  // whitened by the stated noise times the other views' group scales
  int residuals = 0;
  double threshold = 0.0;  // chi2 above this rejects the view
  double tail_factor = 1.0;  // the other views' whitened squares' relative variance over a Gaussian's (>= 1)
  bool rejected = false;
};

struct RejectedView {
  std::string view_id;
  std::string stage;   // "correspondence" (could not be used at all) or "residual" (failed the test)
  std::string reason;  // plain language, with the numbers
  double chi2 = 0.0;   // residual stage only
  int residuals = 0;
  double threshold = 0.0;
};

struct RobustCalibration {
  CalibrationResult result;            // the requested estimator on the accepted views
  std::vector<std::string> accepted;   // view ids, input order
  std::vector<RejectedView> rejected;  // in order of rejection
  std::vector<ViewTest> tests;         // every input view's test against the robust fit
  LineDistortion rejection_distortion = LineDistortion::kNone;  // the robust fit's model
  VarianceFactors rejection_noise;     // the robust fit's noise scales (variance factors)
};

// The chi-square quantile: x with chi_square_survival(x, dof) = p.
double chi_square_quantile_upper(double p, int dof);
// Fisher's F quantile: x with f_distribution_survival(x, d1, d2) = p.
double f_distribution_quantile_upper(double p, double d1, double d2);

Expected<RobustCalibration> calibrate_rejecting_bad_views(const CalibrationInput& input,
                                                          const CalibrationOptions& options = {},
                                                          const ViewRejectionOptions& rejection = {});

}  // namespace lscal
