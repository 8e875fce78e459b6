// lscal diff: two calibrations of one rig (before and after transport, two sessions), compared
// with the uncertainty of both.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "lscal/calib/session/verification_io.h"

namespace lscal::cli {

namespace {

const char* kDiffHelp = R"(usage: lscal diff RIG_A RIG_B [options]

Compares the calibrations stored in two rig files of the same rig (docs/method.md, "Differences
of calibrations"): each parameter's difference b - a with the combined sigma sqrt(sigma_a^2 +
sigma_b^2) and its significance, a joint test of all differences against Sigma_a + Sigma_b
(F-tests when the rig files store the redundancy their noise was estimated with, as verify's;
else chi-square), and what the difference does on the object: how far the point each sensor
pixel sees moves on a plane at the working distance, along the sensor line and across the view
plane, in mm with its sigma. Both rig files need the covariance (lscal calibrate stores it).

options:
  --distance M     working distance along the line camera's optical axis (default: the rig
                   file's accuracy.working_distance_m, else 1 m)
  --alpha P        level of the joint test; each parameter is tested at P / n (default 0.01)
  --json FILE      also write the whole comparison as JSON
  --quiet          print only the summary line

exit codes: 0 no significant difference; 4 a significant difference; 3 cannot compare (a rig
file has no covariance); 2 bad input (unreadable rig files, different rigs, bad options);
1 internal error.
)";

}  // namespace

int run_diff(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "quiet"}, {"distance", "alpha", "json"});
  if (!args) return report_error("diff", args.error());
  if (args->flag("help")) {
    std::cout << kDiffHelp;
    return kExitOk;
  }
  if (args->positional().size() != 2) {
    std::cerr << kDiffHelp;
    return kExitBadInput;
  }
  const std::string path_a = args->positional()[0], path_b = args->positional()[1];
  auto rig_a = load_rig_file(path_a);
  if (!rig_a) return report_error("diff", rig_a.error());
  auto rig_b = load_rig_file(path_b);
  if (!rig_b) return report_error("diff", rig_b.error());
  if (rig_a->rig_id != rig_b->rig_id || rig_a->line_sensor_pixels != rig_b->line_sensor_pixels)
    return report_error("diff", Error(ErrorCode::kInvalidArgument,
                                      path_a + " and " + path_b + " describe different rigs ('" + rig_a->rig_id + "', " +
                                          std::to_string(rig_a->line_sensor_pixels) + " pixels; '" + rig_b->rig_id + "', " +
                                          std::to_string(rig_b->line_sensor_pixels) + " pixels): only calibrations of one rig compare"));
  DiffOptions options;
  if (rig_a->accuracy) options.working_distance_m = rig_a->accuracy->working_distance_m;
  auto distance = args->number("distance", options.working_distance_m);
  auto alpha = args->number("alpha", options.alpha);
  if (!distance) return report_error("diff", distance.error());
  if (!alpha) return report_error("diff", alpha.error());
  options.working_distance_m = *distance;
  options.alpha = *alpha;
  if (Status s = options.check(); !s) return report_error("diff", s.error());
  auto a = reference_calibration(*rig_a, path_a);
  if (!a) return report_error("diff", a.error());
  auto b = reference_calibration(*rig_b, path_b);
  if (!b) return report_error("diff", b.error());
  for (const auto* c : {&*a, &*b})
    if (!c->parameters.valid) {
      std::cerr << "lscal diff: cannot compare: " << c->missing_covariance_reason << "\n";
      return kExitQualityFailed;
    }
  auto d = compare_calibrations(*a, *b, options);
  if (!d) return report_error("diff", d.error());
  if (auto json_path = args->get("json"))
    if (Status s = write_file_atomically(*json_path, difference_to_json(*d, path_a, path_b).dump(2) + "\n"); !s)
      return report_error("diff", s.error());

  if (!args->flag("quiet")) {
    std::printf("a = %s, b = %s\n", path_a.c_str(), path_b.c_str());
    std::printf("%-10s %16s %16s %14s %12s %7s %9s\n", "parameter", "a", "b", "b - a", "sigma", "z", "p");
    for (const ParameterDifference& p : d->parameters)
      std::printf("%-10s %16.9g %16.9g %14s %12s %+7.2f %9.3g%s\n", p.name.c_str(), p.a, p.b,
                  parameter_amount_text(p.difference, p.unit, true).c_str(), parameter_amount_text(p.sigma, p.unit).c_str(), p.z,
                  p.p_value, p.significant ? "  significant" : "");
    std::printf("view plane at %.3g m (along the sensor line / across the view plane, mm):\n", d->working_distance_m);
    const size_t step = std::max<size_t>(1, d->displacement.size() / 8);
    for (size_t i = 0; i < d->displacement.size(); i += step) {
      const PlaneDisplacement& p = d->displacement[i];
      std::printf("  pixel %6.0f: along %+8.4f +- %.4f, across %+8.4f +- %.4f\n", p.v_px, p.along_mm, p.sigma_along_mm, p.across_mm,
                  p.sigma_across_mm);
    }
  }
  std::printf("%s\n", d->summary.c_str());
  return any_significant(*d) ? kExitRecalibrate : kExitOk;
}

}  // namespace lscal::cli
