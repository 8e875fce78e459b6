// Scans of moving targets (issue 13): the rectification's speed and the rendered experiment.
//   build/release/bench/lscal_scan_bench rectify           # 2048 x 4000 scan -> metric grid (ms)
//   build/release/bench/lscal_scan_bench corners [BLUR]    # noise-free scan-corner error vs the truth (px)
//   build/release/bench/lscal_scan_bench groups [N [BLUR [DN]]]      # per feature group: errors vs truth, and
//                                                                    # which group makes the joint V_x inefficient
//   build/release/bench/lscal_scan_bench experiment [N [BLUR [DN]]]  # N (50) rendered 2048 x 2400 scans, 12 triggers,
//                                                                    # blur (1 px), read noise (2 DN of 255; 0: noise-free)
//   build/release/bench/lscal_scan_bench pattern [N [BLUR [DN]]]     # the same with lscal's triangle pattern: its edges in
//                                                                    # every row and its markers in the frames (no rectification)
// The experiment prints, over N trials of the paper scene (paper_scan_scene: 0.1 mm per line, the
// target about 1 m away): the joint and frames-only V errors against the CRLB-implied mean absolute
// error, the along-track pixel size's error and z, and the rectified chessboard at 0.1 mm per pixel
// (corner RMS, sigma-map z RMS).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <ctime>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "lscal/calib/measure/scan_measurement.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/rectification.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/simulate/render_scan.h"
#include "lscal/calib/simulate/scan_experiment.h"

namespace {

using namespace lscal;

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

int bench_rectify() {
  const ScanScene scene = paper_scan_scene(ScanTargetKind::kChessboard, 4000, 1e-4, 0);
  cv::Mat scan(scene.lines, scene.geometry.intrinsics.sensor_pixels, CV_16U);
  cv::randu(scan, 0, 65535);  // the content does not change the cost
  for (double pixel_mm : {0.1, 0.2}) {
    auto grid = scan_footprint_grid(scene.geometry, scene.lines, pixel_mm * 1e-3);
    if (!grid) {
      std::fprintf(stderr, "%s\n", grid.error().message.c_str());
      return 1;
    }
    for (int threads : {1, 0}) {
      cv::setNumThreads(threads == 0 ? -1 : threads);
      double best_map = 1e9, best_remap = 1e9, best_cpu = 1e9;
      for (int rep = 0; rep < 5; ++rep) {
        // Wall time, and with one thread the thread's CPU time (the machine may be shared).
        const double c0 = cpu_ms();
        const auto t0 = std::chrono::steady_clock::now();
        auto map = build_rectification_map(scene.geometry, *grid);
        const auto t1 = std::chrono::steady_clock::now();
        const cv::Mat out = rectify_scan(scan, *map);
        const auto t2 = std::chrono::steady_clock::now();
        best_cpu = std::min(best_cpu, cpu_ms() - c0);
        best_map = std::min(best_map, std::chrono::duration<double, std::milli>(t1 - t0).count());
        best_remap = std::min(best_remap, std::chrono::duration<double, std::milli>(t2 - t1).count());
      }
      std::printf("rectify %d x %d scan -> %d x %d at %.1f mm/px, %s: wall map %.1f ms + remap %.1f ms = %.1f ms", scan.rows, scan.cols,
                  grid->width, grid->height, pixel_mm, threads == 1 ? "1 thread" : "all threads", best_map, best_remap,
                  best_map + best_remap);
      if (threads == 1) std::printf("; CPU %.1f ms", best_cpu);
      std::printf(" (best of 5)\n");
    }
  }
  return 0;
}

int bench_experiment(int runs, double blur, double noise_dn, ScanTargetKind kind = ScanTargetKind::kChessboard) {
  const ScanScene scene = paper_scan_scene(kind, 2400, 1e-4, 12);
  ScanTrialOptions options;
  options.render.image.bit_depth = 16;
  options.render.image.blur_sigma_px = blur;
  options.render.image.read_noise_dn = noise_dn;
  options.render.image.shot_noise = noise_dn > 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto summary = run_scan_experiment(scene, runs, 1000, options);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!summary) {
    std::fprintf(stderr, "%s\n", summary.error().message.c_str());
    return 1;
  }
  std::printf("scan-rendered %s (2048 x 2400, 0.1 mm/line, 12 triggers, blur %.2f px, %.1f DN%s, 16 bit), %.1f s: %s",
              kind == ScanTargetKind::kPattern ? "pattern" : "chessboard", blur, noise_dn,
              noise_dn > 0 ? " + shot noise" : "", s, to_text(*summary).c_str());
  return 0;
}

// The scan-corner detector's error against the truth on one noise-free render (blur as given):
// detect_scan_chessboard (refine_scan_corners), and cornerSubPix alone (refine_corners on the float
// scan) with half windows 3..20 for comparison.
int bench_corners(double blur) {
  const ScanScene scene = paper_scan_scene(ScanTargetKind::kChessboard, 2400, 1e-4, 12);
  ScanRenderOptions ro;
  ro.image.bit_depth = 16;
  ro.image.blur_sigma_px = blur;
  ro.image.read_noise_dn = 0;
  ro.image.shot_noise = false;
  auto scan = render_scan(scene, ro);
  if (!scan) return 1;
  auto found = detect_scan_chessboard(scan->image, scene.board);
  if (!found) return 1;
  std::vector<Eigen::Vector2d> truth(found->size(), Eigen::Vector2d::Constant(std::nan("")));
  for (const auto& c : scan->corners) truth[static_cast<size_t>(c.id)] = c.scan;
  auto report = [&](const char* name, const std::vector<Eigen::Vector2d>& uv) {
    const auto g = relabel_grid(uv, scene.board, match_grid(uv, scene.board, truth, 4).labelling);
    Eigen::Vector2d mean = Eigen::Vector2d::Zero(), ms = Eigen::Vector2d::Zero();
    int n = 0;
    for (size_t i = 0; i < g.size(); ++i) {
      if (!truth[i].allFinite()) continue;
      const Eigen::Vector2d e = g[i] - truth[i];
      mean += e, ms += e.cwiseAbs2(), ++n;
    }
    mean /= n, ms /= n;
    std::printf("blur %.2f %-22s n %d: mean (u %.2e, v %.2e) RMS (u %.2e, v %.2e) px\n", blur, name, n, mean.x(), mean.y(),
                std::sqrt(ms.x()), std::sqrt(ms.y()));
  };
  report("detect_scan_chessboard", *found);
  std::vector<Eigen::Vector2d> xy;
  for (const auto& q : *found) xy.emplace_back(q.y(), q.x());
  for (int half : {3, 10, 20}) {
    auto r = refine_corners(scan->image, xy, half);
    std::vector<Eigen::Vector2d> uv;
    for (const auto& q : r) uv.emplace_back(q.y(), q.x());
    report(("float cornerSubPix " + std::to_string(half)).c_str(), uv);
  }

  return 0;
}

// Per feature group: the measured corners' errors against the truth (scan corners in the scan,
// corners in the trigger frames) beside the noise the joint fit's residuals give, and the joint
// V_x error against its CRLB-implied MAE with each group as measured or replaced by the truth plus
// Gaussian noise of the measured RMS (which group makes the joint estimate inefficient).
int bench_groups(int runs, double blur, double noise_dn) {
  const ScanScene scene = paper_scan_scene(ScanTargetKind::kChessboard, 2400, 1e-4, 12);
  ScanRenderOptions ro;
  ro.image.bit_depth = 16;
  ro.image.blur_sigma_px = blur;
  ro.image.read_noise_dn = noise_dn;
  ro.image.shot_noise = noise_dn > 0;
  CalibrationState rig;
  rig.camera.intrinsics = scene.geometry.intrinsics;
  rig.camera.line_from_frame = scene.line_from_frame;
  rig.frame_camera = scene.frame_camera;
  const char* names[4] = {"both measured", "frames synthetic", "scan synthetic", "both synthetic"};
  double mae[4] = {0, 0, 0, 0}, crlb[4] = {0, 0, 0, 0}, z2[4] = {0, 0, 0, 0};
  Eigen::Vector2d scan_mean = Eigen::Vector2d::Zero(), scan_ms = Eigen::Vector2d::Zero();
  Eigen::Vector2d frame_mean = Eigen::Vector2d::Zero(), frame_ms = Eigen::Vector2d::Zero();
  double frame_shift_ms = 0, scan_sigma = 0, frame_sigma = 0;
  int ns = 0, nf = 0, nframes = 0, ok = 0;
  std::mt19937_64 rng(99);
  std::normal_distribution<double> gauss;
  for (int k = 0; k < runs; ++k) {
    ro.image.seed = 1000 + static_cast<uint64_t>(k);
    auto scan = render_scan(scene, ro);
    if (!scan) return 1;
    std::vector<std::pair<double, cv::Mat>> frames;
    for (const auto& f : scan->frames) frames.emplace_back(f.line, f.image);
    auto measured = measure_chessboard_scan(scan->image, frames, scene.board, rig, MotionOptions{}, {});
    if (!measured) {
      std::fprintf(stderr, "run %d: %s\n", k, measured.error().message.c_str());
      continue;
    }
    const ScanObservations& obs = measured->observations;
    const auto object = scene.board.object_points();
    auto id_of = [&](const Eigen::Vector2d& xy) {
      for (size_t i = 0; i < object.size(); ++i)
        if ((object[i].head<2>() - xy).norm() < 1e-9) return static_cast<int>(i);
      return -1;
    };
    ScanObservations syn_frames = obs, syn_scan = obs;
    double s2 = 0, f2 = 0;
    int sn = 0, fn = 0;
    for (size_t i = 0; i < obs.scan_points.size(); ++i) {
      const int id = id_of(obs.scan_points[i].target);
      for (const auto& c : scan->corners)
        if (c.id == id) {
          const Eigen::Vector2d e = obs.scan_points[i].scan - c.scan;
          scan_mean += e, scan_ms += e.cwiseAbs2(), ++ns;
          s2 += e.squaredNorm(), sn += 2;
          syn_scan.scan_points[i].scan = c.scan;
        }
    }
    for (size_t j = 0; j < obs.frames.size(); ++j) {
      const RenderedTriggerFrame* tf = nullptr;
      for (const auto& f : scan->frames)
        if (std::abs(f.line - obs.frames[j].line) < 1e-9) tf = &f;
      if (!tf) continue;
      Eigen::Vector2d shift = Eigen::Vector2d::Zero();
      int m = 0;
      for (size_t i = 0; i < obs.frames[j].points.size(); ++i) {
        const int id = id_of(obs.frames[j].points[i].target);
        for (const auto& t : tf->truth)
          if (t.id == id) {
            const Eigen::Vector2d e = obs.frames[j].points[i].pixel - t.pixel;
            frame_mean += e, frame_ms += e.cwiseAbs2(), ++nf;
            shift += e, ++m;
            f2 += e.squaredNorm(), fn += 2;
            syn_frames.frames[j].points[i].pixel = t.pixel;
          }
      }
      if (m > 0) frame_shift_ms += (shift / m).squaredNorm() / 2, ++nframes;
    }
    const double s_rms = std::sqrt(s2 / sn), f_rms = std::sqrt(f2 / fn);
    for (auto& p : syn_scan.scan_points) p.scan += s_rms * Eigen::Vector2d(gauss(rng), gauss(rng));
    for (auto& f : syn_frames.frames)
      for (auto& p : f.points) p.pixel += f_rms * Eigen::Vector2d(gauss(rng), gauss(rng));
    ScanObservations syn_both = syn_scan;
    syn_both.frames = syn_frames.frames;
    const ScanObservations* variants[4] = {&obs, &syn_frames, &syn_scan, &syn_both};
    bool all = true;
    double e[4], c[4], z[4];
    for (int v = 0; v < 4 && all; ++v) {
      auto est = calibrate_motion(rig, *variants[v], MotionOptions{}, true);
      if (!est || !est->joint.success) {
        all = false;
        break;
      }
      if (v == 0) scan_sigma += est->options.scan_sigma_px, frame_sigma += est->options.frame_sigma_px;
      auto cr = motion_crlb(rig, scene.geometry, *variants[v], est->options);
      if (!cr) {
        all = false;
        break;
      }
      e[v] = std::abs(est->joint.geometry.velocity.x() - scene.geometry.velocity.x());
      c[v] = std::sqrt(2 / M_PI) * std::sqrt((*cr)(0, 0));
      z[v] = e[v] * e[v] / est->joint.covariance(0, 0);
    }
    if (!all) continue;
    ++ok;
    for (int v = 0; v < 4; ++v) mae[v] += e[v], crlb[v] += c[v], z2[v] += z[v];
  }
  if (ok == 0) return 1;
  scan_mean /= ns, frame_mean /= nf;
  std::printf("groups: %d runs, blur %.2f px, %.1f DN\n", ok, blur, noise_dn);
  std::printf("  scan corners vs truth: mean (u %.4f, v %.4f) RMS (u %.4f, v %.4f) px; joint residual sigma %.4f px\n", scan_mean.x(),
              scan_mean.y(), std::sqrt(scan_ms.x() / ns), std::sqrt(scan_ms.y() / ns), scan_sigma / ok);
  std::printf("  frame corners vs truth: mean (x %.4f, y %.4f) RMS (x %.4f, y %.4f) px; per-frame mean shift RMS %.4f px (independent: "
              "%.4f); joint residual sigma %.4f px\n",
              frame_mean.x(), frame_mean.y(), std::sqrt(frame_ms.x() / nf), std::sqrt(frame_ms.y() / nf), std::sqrt(frame_shift_ms / nframes),
              std::sqrt((frame_ms.x() + frame_ms.y()) / (2 * nf) / (static_cast<double>(nf) / nframes)), frame_sigma / ok);
  for (int v = 0; v < 4; ++v)
    std::printf("  %-17s joint MAE V_x %.3e, CRLB-implied %.3e m/line: ratio %.3f, V_x z RMS %.3f\n", names[v], mae[v] / ok, crlb[v] / ok,
                mae[v] / crlb[v], std::sqrt(z2[v] / ok));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "rectify";
  if (what == "rectify") return bench_rectify();
  if (what == "corners") return bench_corners(argc > 2 ? std::atof(argv[2]) : 1.0);
  if (what == "groups") return bench_groups(argc > 2 ? std::atoi(argv[2]) : 20, argc > 3 ? std::atof(argv[3]) : 1.0,
                                             argc > 4 ? std::atof(argv[4]) : 2.0);
  if (what == "pattern") return bench_experiment(argc > 2 ? std::atoi(argv[2]) : 50, argc > 3 ? std::atof(argv[3]) : 1.0,
                                                  argc > 4 ? std::atof(argv[4]) : 2.0, ScanTargetKind::kPattern);
  if (what == "experiment") return bench_experiment(argc > 2 ? std::atoi(argv[2]) : 50, argc > 3 ? std::atof(argv[3]) : 1.0,
                                                     argc > 4 ? std::atof(argv[4]) : 2.0);
  std::fprintf(stderr, "usage: lscal_scan_bench rectify | corners [BLUR] | groups [N [BLUR [DN]]] | experiment [N [BLUR [DN]]] | pattern [N [BLUR [DN]]]\n");
  return 2;
}
