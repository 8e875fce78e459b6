// lscal simulate: the paper's simulation experiments, one CSV row per setting and estimator and an
// SVG figure per experiment.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/simulate/experiments.h"
#include "lscal/calib/simulate/scan_experiment.h"
#include "lscal/calib/simulate/motion_experiment.h"
#include "lscal/calib/simulate/verification_experiment.h"
#include "svg_plot.h"

namespace lscal::cli {

namespace {

const char* kSimulateHelp = R"(usage: lscal simulate [options]

Runs the simulation experiments of Li, Wen & Qiu (2016), Sec. 4.1, on the paper's rig (Table 4)
and poses M1..M10 (docs/method.md), for the estimators closed, paper-nm, paper-lm, mle, mle-auto
(and mle-prior in the intrinsics experiment). Writes <out>/<experiment>.csv and <experiment>.svg.

options:
  --out DIR            output directory (default out/simulation)
  --experiment NAME    noise, poses, intrinsics, marker-noise or all (default all); or
                       verification: lscal verify's false-alarm and detection rates and lscal
                       diff's rate of significant differences between two calibrations of one
                       rig, over --runs trials (docs/method.md, "Verification"); with --rendered
                       the detections are measured in rendered images (slower); or
                       motion: the motion estimators (closed-form, frames-only, joint) on
                       features of a 2400-line scan with 12 triggers, noise 0.05..1 px, with
                       the CRLB beside each (docs/method.md, "Scans of moving targets"); or
                       scan-rendered: rendered 2048 x 2400 scans (0.1 mm per line, 12 triggers)
                       measured, calibrated (frames-only, joint) and rectified at 0.1 mm/px: V
                       error vs CRLB, along-track size z, rectified corners and sigma-map z
                       (about 3 s per run; writes <out>/scan-rendered.txt)
  --runs N             Monte-Carlo runs per setting (default 100)
  --seed N             base seed (default 1); the same seed gives the same numbers
  --rendered           verification: render and measure the images
  --alpha P            verification: the level of verify and diff (default 0.01)
  --issue-set          verification: only the rigs of issue 15's table (clean, f +0.05 %,
                       v0 +1 px, line_from_frame rotated 0.01 and 0.1 deg), no diff (faster)
  --perturbed-runs N   verification: verify the perturbed rigs in the first N runs only (the
                       clean rig in all --runs; default: all)
  --quiet              no progress on stderr
)";

const char* xlabel(const std::string& experiment) {
  if (experiment == "poses") return "number of poses";
  if (experiment == "intrinsics") return "frame intrinsics noise sigma (px)";
  return "noise sigma (px)";
}

std::string figure(const std::string& experiment, const std::vector<ExperimentRow>& rows) {
  std::vector<std::string> order;
  std::map<std::string, PlotSeries> f, v0;
  PlotSeries crlb_f{"CRLB, k estimated", {}, {}, true}, crlb_v{"CRLB, k estimated", {}, {}, true};
  PlotSeries crlb_f0{"CRLB, k fixed", {}, {}, true}, crlb_v0{"CRLB, k fixed", {}, {}, true};
  for (const auto& r : rows) {
    if (!f.count(r.estimator)) {
      order.push_back(r.estimator);
      f[r.estimator].name = v0[r.estimator].name = r.estimator;
    }
    f[r.estimator].x.push_back(r.x);
    f[r.estimator].y.push_back(r.f.mean_abs);
    v0[r.estimator].x.push_back(r.x);
    v0[r.estimator].y.push_back(r.v0.mean_abs);
    if (r.estimator == rows.front().estimator) {
      crlb_f.x.push_back(r.x), crlb_f.y.push_back(r.crlb_mae_f_k);
      crlb_v.x.push_back(r.x), crlb_v.y.push_back(r.crlb_mae_v0_k);
      crlb_f0.x.push_back(r.x), crlb_f0.y.push_back(r.crlb_mae_f_nok);
      crlb_v0.x.push_back(r.x), crlb_v0.y.push_back(r.crlb_mae_v0_nok);
    }
  }
  PlotPanel pf{"f", xlabel(experiment), "mean absolute error (px)", true, {}};
  PlotPanel pv{"v0", xlabel(experiment), "mean absolute error (px)", true, {}};
  for (const auto& name : order) {
    pf.series.push_back(f[name]);
    pv.series.push_back(v0[name]);
  }
  pf.series.push_back(crlb_f);
  pf.series.push_back(crlb_f0);
  pv.series.push_back(crlb_v);
  pv.series.push_back(crlb_v0);
  return svg_plot("lscal simulate: experiment '" + experiment + "' (" + std::to_string(rows.front().runs) +
                      " runs per point)",
                  {pf, pv});
}

// The verification trials: <out>/verification[-rendered].csv and the table on stdout (markdown).
int run_verification_experiment(const Args& args, int runs, uint64_t seed, const std::filesystem::path& out) {
  VerificationTrialOptions options;
  options.rendered = args.flag("rendered");
  auto alpha = args.number("alpha", options.alpha);
  if (!alpha) return report_error("simulate", alpha.error());
  options.alpha = *alpha;
  options.diff = !args.flag("issue-set");
  auto perturbed = args.number("perturbed-runs", -1);
  if (!perturbed) return report_error("simulate", perturbed.error());
  if (*perturbed < -1 || *perturbed != std::floor(*perturbed))
    return report_error("simulate", Error(ErrorCode::kInvalidArgument, "--perturbed-runs: must be a whole number of runs (0 or more)"));
  options.perturbed_trials = static_cast<int>(*perturbed);
  TrialProgressFn progress;
  if (!args.flag("quiet"))
    progress = [](int done, int total) { std::cerr << "\rverification: trial " << done << "/" << total << "   " << std::flush; };
  auto rows = run_verification_trials(paper_rig(), args.flag("issue-set") ? issue_perturbations() : standard_perturbations(), runs, seed, options, progress);
  if (!args.flag("quiet")) std::cerr << "\n";
  if (!rows) return report_error("simulate", rows.error());
  const std::string name = options.rendered ? "verification-rendered" : "verification";
  std::string csv = verification_csv_header() + "\n";
  for (const auto& r : *rows) csv += to_csv(r) + "\n";
  if (Status st = write_file_atomically(out / (name + ".csv"), csv); !st) return report_error("simulate", st.error());
  std::printf("| rig | trials | recalibrate (diff: significant) | rate | 95 %% interval | most often named | perturbed parameter named |\n"
              "|---|---|---|---|---|---|---|\n");
  for (const auto& r : *rows)
    std::printf("| %s | %d%s | %d | %.1f %% | %.1f-%.1f %% | %s | %s |\n", r.perturbation.c_str(), r.trials - r.failures,
                r.failures ? (" (" + std::to_string(r.failures) + " failed)").c_str() : "", r.positives, 100 * r.rate, 100 * r.rate_low,
                100 * r.rate_high, r.most_named.empty() ? "-" : (r.most_named + " (" + std::to_string(r.most_named_count) + ")").c_str(),
                r.positives > 0 && r.named_true >= 0 && r.perturbation.find("none") == std::string::npos &&
                        r.perturbation.find("diff") == std::string::npos
                    ? (std::to_string(r.named_true) + " of " + std::to_string(r.positives)).c_str()
                    : "-");
  std::cout << "wrote " << (out / (name + ".csv")).string() << "\n";
  return kExitOk;
}

// The motion estimators' noise sweep: <out>/motion.csv and motion.svg.
int run_motion(const Args& args, int runs, uint64_t seed, const std::filesystem::path& out) {
  MotionProgressFn progress;
  if (!args.flag("quiet"))
    progress = [](int done, int total) {
      if (done % 10 == 0 || done == total) std::cerr << "\rmotion: run " << done << "/" << total << "   " << std::flush;
    };
  auto rows = run_motion_experiment(runs, seed, progress);
  if (!args.flag("quiet")) std::cerr << "\n";
  if (!rows) return report_error("simulate", rows.error());
  std::string csv = motion_experiment_csv_header() + "\n";
  std::vector<std::string> order;
  std::map<std::string, PlotSeries> vx, vx_crlb, along, along_crlb;
  for (const auto& r : *rows) {
    csv += to_csv(r) + "\n";
    if (!vx.count(r.estimator)) {
      order.push_back(r.estimator);
      vx[r.estimator].name = along[r.estimator].name = r.estimator;
      vx_crlb[r.estimator] = along_crlb[r.estimator] = PlotSeries{"CRLB, " + r.estimator + "'s data", {}, {}, true};
    }
    vx[r.estimator].x.push_back(r.scan_sigma_px);
    vx[r.estimator].y.push_back(r.mae_vx * 1e6);
    vx_crlb[r.estimator].x.push_back(r.scan_sigma_px);
    vx_crlb[r.estimator].y.push_back(r.crlb_mae_vx * 1e6);
    along[r.estimator].x.push_back(r.scan_sigma_px);
    along[r.estimator].y.push_back(r.mae_along_rel * 100);
    along_crlb[r.estimator].x.push_back(r.scan_sigma_px);
    along_crlb[r.estimator].y.push_back(r.crlb_mae_along_rel * 100);
  }
  PlotPanel pv{"V_x", "scan noise sigma (px; frames 2x)", "mean absolute error (um per line)", true, {}};
  PlotPanel pa{"along-track pixel size", "scan noise sigma (px; frames 2x)", "mean absolute error (%)", true, {}};
  for (const auto& name : order) {
    pv.series.push_back(vx[name]);
    pa.series.push_back(along[name]);
  }
  for (const char* name : {"frames-only", "joint"}) {
    if (!vx_crlb.count(name)) continue;
    pv.series.push_back(vx_crlb[name]);
    pa.series.push_back(along_crlb[name]);
  }
  if (Status st = write_file_atomically(out / "motion.csv", csv); !st) return report_error("simulate", st.error());
  const std::string svg = svg_plot("lscal simulate: experiment 'motion' (" + std::to_string(runs) + " runs per point)", {pv, pa});
  if (Status st = write_file_atomically(out / "motion.svg", svg); !st) return report_error("simulate", st.error());
  std::cout << "wrote " << (out / "motion.csv").string() << " and " << (out / "motion.svg").string() << "\n";
  return kExitOk;
}

}  // namespace

int run_simulate(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "quiet", "rendered", "issue-set"}, {"out", "experiment", "runs", "seed", "alpha", "perturbed-runs"});
  if (!args) return report_error("simulate", args.error());
  if (args->flag("help")) {
    std::cout << kSimulateHelp;
    return kExitOk;
  }
  if (!args->positional().empty())
    return report_error("simulate", Error(ErrorCode::kInvalidArgument, "unexpected argument '" + args->positional()[0] + "'"));
  auto runs = args->integer("runs", 100);
  if (!runs) return report_error("simulate", runs.error());
  if (*runs < 1) return report_error("simulate", Error(ErrorCode::kInvalidArgument, "--runs: must be at least 1"));
  auto seed = args->integer("seed", 1);
  if (!seed) return report_error("simulate", seed.error());
  const std::string which = args->get_or("experiment", "all");
  std::vector<std::string> experiments = which == "all" ? experiment_names() : std::vector<std::string>{which};
  const std::filesystem::path out = args->get_or("out", "out/simulation");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return report_error("simulate", Error(ErrorCode::kIo, out.string() + ": " + ec.message()));

  if (which == "verification") return run_verification_experiment(*args, *runs, static_cast<uint64_t>(*seed), out);
  if (which == "motion") return run_motion(*args, *runs, static_cast<uint64_t>(*seed), out);
  if (which == "scan-rendered") {
    ScanTrialOptions options;
    options.render.image.bit_depth = 16;
    auto summary = run_scan_experiment(paper_scan_scene(ScanTargetKind::kChessboard, 2400, 1e-4, 12), *runs,
                                       static_cast<uint64_t>(*seed), options);
    if (!summary) return report_error("simulate", summary.error());
    const std::string text = "scan-rendered (2048 x 2400, 0.1 mm/line, 12 triggers, blur 1 px, 2 DN + shot noise, 16 bit): " +
                             to_text(*summary);
    std::cout << text;
    if (Status st = write_file_atomically(out / "scan-rendered.txt", text); !st) return report_error("simulate", st.error());
    return kExitOk;
  }
  const SimulatedRig rig = paper_rig();
  for (const std::string& name : experiments) {
    auto settings = experiment_settings(name);
    if (!settings) return report_error("simulate", settings.error());
    const auto estimators = standard_estimators(name);
    std::string csv = experiment_csv_header() + "\n";
    std::vector<ExperimentRow> all;
    for (size_t i = 0; i < settings->size(); ++i) {
      const ExperimentSetting& s = (*settings)[i];
      ProgressFn progress;
      if (!args->flag("quiet")) {
        progress = [&](int done, int total) {
          if (done % 10 == 0 || done == total)
            std::cerr << "\r" << name << ": setting " << i + 1 << "/" << settings->size() << " (x = " << s.x << "), run "
                      << done << "/" << total << "   " << std::flush;
        };
      }
      auto rows = run_experiment_setting(rig, s, estimators, *runs, static_cast<uint64_t>(*seed) * 1000 + i, progress);
      if (!rows) return report_error("simulate", rows.error());
      for (const auto& r : *rows) {
        csv += to_csv(r) + "\n";
        all.push_back(r);
      }
    }
    if (!args->flag("quiet")) std::cerr << "\n";
    if (Status st = write_file_atomically(out / (name + ".csv"), csv); !st) return report_error("simulate", st.error());
    if (Status st = write_file_atomically(out / (name + ".svg"), figure(name, all)); !st) return report_error("simulate", st.error());
    std::cout << "wrote " << (out / (name + ".csv")).string() << " and " << (out / (name + ".svg")).string() << "\n";
  }
  return kExitOk;
}

}  // namespace lscal::cli
