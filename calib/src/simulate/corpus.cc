// The corpus's scenes: random rigs, lenses, sensors and poses per kind, and sessions written from
// them (corpus.h). The images come from corpus_render.cc, never from render.cc.
#include <algorithm>
#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "core/strprintf.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/session/serialization.h"
#include "lscal/calib/session/session.h"
#include "lscal/calib/simulate/corpus.h"

namespace lscal {

const std::vector<CorpusKind>& all_corpus_kinds() {
  static const std::vector<CorpusKind> kinds = {CorpusKind::kExact,   CorpusKind::kBlurAfter, CorpusKind::kSupersampled,
                                                CorpusKind::kDefocus, CorpusKind::kRotated,   CorpusKind::kBits12,
                                                CorpusKind::kHiddenMarker};
  return kinds;
}

const char* to_string(CorpusKind kind) {
  switch (kind) {
    case CorpusKind::kExact: return "exact";
    case CorpusKind::kBlurAfter: return "blur-after";
    case CorpusKind::kSupersampled: return "supersampled";
    case CorpusKind::kDefocus: return "defocus";
    case CorpusKind::kRotated: return "rotated";
    case CorpusKind::kBits12: return "bits12";
    case CorpusKind::kHiddenMarker: return "hidden-marker";
  }
  return "exact";
}

Expected<CorpusKind> parse_corpus_kind(const std::string& name) {
  std::string known;
  for (CorpusKind k : all_corpus_kinds()) {
    if (name == to_string(k)) return k;
    known += std::string(known.empty() ? "" : ", ") + to_string(k);
  }
  return Error(ErrorCode::kInvalidArgument, "unknown corpus kind '" + name + "' (expected one of " + known + ")");
}

CorpusSize CorpusSize::small() {
  CorpusSize s;
  s.frame_width = 480;
  s.frame_height = 360;
  s.poses_min = s.poses_max = 6;
  s.lines = 4;
  return s;
}

namespace {

using Rng = std::mt19937_64;

double uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

// A rig whose cameras both look at the point `d0` metres along the frame camera's axis from
// `baseline_m` apart, the line camera rolled by `roll_deg` about its own axis.
Rigid3d converging_line_from_frame(Rng& rng, double d0, double baseline_m, double roll_deg) {
  const double a = uniform(rng, 0, 2 * M_PI);
  const Eigen::Vector3d centre(baseline_m * std::cos(a), baseline_m * std::sin(a), uniform(rng, -0.02, 0.02));
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, d0) - centre).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d frame_from_line_R;
  frame_from_line_R << x, y, z;
  frame_from_line_R = frame_from_line_R * Eigen::AngleAxisd(roll_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Rigid3d(frame_from_line_R, centre).inverse();
}

// The operator's hand over marker `id`: a rounded tip centred on the marker, the arm reaching away
// from the pattern's centre beyond the sheet.
Occluder hand_over(const Pattern& p, const PatternMarker& m) {
  const Eigen::Vector2d centre(0.5 * p.triangle_width, 0.5 * p.height());
  const Eigen::Vector2d out = (m.centre - centre).normalized();
  const Eigen::Vector2d side(-out.y(), out.x());
  const double r = 1.6 * p.marker_size;  // the X-corner's squares reach sqrt(2) marker sizes
  Occluder o;
  for (int k = 0; k <= 12; ++k) {  // the half circle of the tip, towards the pattern
    const double a = M_PI * k / 12.0;
    o.polygon.push_back(m.centre + r * (std::cos(a) * side - std::sin(a) * out));
  }
  const double reach = p.sheet_width + p.sheet_height;
  o.polygon.push_back(m.centre - r * side + reach * out);
  o.polygon.push_back(m.centre + r * side + reach * out);
  o.level = 0.42;
  return o;
}

// Signed distances of the polygon's vertices to the cut line a X + b Y + c = 0 all of one sign.
bool clear_of_cut(const Occluder& o, const Eigen::Vector3d& line) {
  int pos = 0, neg = 0;
  for (const auto& v : o.polygon) (line.x() * v.x() + line.y() * v.y() + line.z() > 0 ? pos : neg)++;
  return pos == 0 || neg == 0;
}

// The points whose images must stay in the frame: the triangles' corners and the markers' squares.
std::vector<Eigen::Vector2d> frame_extent_points(const Pattern& p) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k <= p.num_triangles; ++k) {
    pts.emplace_back(0, k * p.triangle_height);
    pts.emplace_back(p.triangle_width, k * p.triangle_height);
  }
  for (const auto& m : p.markers)
    for (double dx : {-1.0, 1.0})
      for (double dy : {-1.0, 1.0}) pts.push_back(m.centre + p.marker_size * Eigen::Vector2d(dx, dy));
  return pts;
}

// Usable: the frame sees every marker square inside the image, not too oblique, markers at least
// 7 px; the view plane cuts all 2n feature lines with every edge well inside the sensor.
bool usable_pose(const SimulatedRig& rig, const Rigid3d& frame_from_pattern) {
  const FrameCamera& cam = rig.frame_camera;
  const double margin = 6.0;
  for (const auto& P : frame_extent_points(rig.pattern)) {
    const Eigen::Vector3d x = frame_from_pattern * Eigen::Vector3d(P.x(), P.y(), 0.0);
    if (!(x.z() > 0.1)) return false;
    const Eigen::Vector2d px = cam.project(x);
    if (px.x() < margin || px.y() < margin || px.x() > cam.width - 1 - margin || px.y() > cam.height - 1 - margin) return false;
  }
  const Eigen::Vector3d c = frame_from_pattern * Eigen::Vector3d(0.5 * rig.pattern.triangle_width, 0.5 * rig.pattern.height(), 0);
  const Eigen::Vector3d normal = frame_from_pattern.rotation_matrix().col(2);
  if (std::abs(normal.dot(c.normalized())) < 0.55) return false;  // more than ~57 deg oblique
  if (cam.fx() * rig.pattern.marker_size / c.norm() * std::abs(normal.dot(c.normalized())) < 7.0) return false;
  const Rigid3d line_from_pattern = rig.line_camera.line_from_frame * frame_from_pattern;
  const Eigen::Matrix3d R = line_from_pattern.rotation_matrix();
  auto cut = cut_pattern_with_plane(rig.pattern, Eigen::Vector4d(R(0, 0), R(0, 1), R(0, 2), line_from_pattern.translation.x()));
  if (!cut) return false;
  const LineScanIntrinsics& in = rig.line_camera.intrinsics;
  for (const auto& P : cut->points) {
    const Eigen::Vector3d x = line_from_pattern * Eigen::Vector3d(P.x(), P.y(), 0.0);
    if (!(x.z() > 0.1)) return false;
    const double v = in.project_normalised(x.y() / x.z());
    if (!(v > 12 && v < in.sensor_pixels - 13)) return false;
  }
  return true;
}

// The radial distortion keeps growing up to `reach` times the image's corner radius.
bool lens_monotonic(const FrameCamera& cam, double reach) {
  const double rc = std::hypot(std::max(cam.cx(), cam.width - cam.cx()) / cam.fx(), std::max(cam.cy(), cam.height - cam.cy()) / cam.fy());
  double prev = 0;
  for (int k = 1; k <= 200; ++k) {
    const double r = reach * 1.5 * rc * k / 200.0;  // undistorted radius: barrel lenses stretch it
    const double rd = (cam.project(Eigen::Vector3d(r, 0, 1)).x() - cam.cx()) / cam.fx();
    if (!(rd > prev)) return false;
    prev = rd;
    if (rd > reach * rc) return true;
  }
  return true;
}

CorpusImaging random_imaging(Rng& rng, ImageFormation formation) {
  CorpusImaging im;
  im.formation = formation;
  im.blur_px = formation == ImageFormation::kDefocusDisk ? uniform(rng, 1.0, 2.2) : uniform(rng, 0.7, 1.4);
  im.full_well_electrons = uniform(rng, 8000, 25000);
  im.read_noise_electrons = uniform(rng, 5, 30);
  im.white = uniform(rng, 0.6, 0.85);
  im.black = uniform(rng, 0.04, 0.1);
  im.background = uniform(rng, 0.15, 0.45);
  im.illumination_gradient = uniform(rng, -0.15, 0.15);
  return im;
}

}  // namespace

Expected<CorpusSession> random_corpus_session(CorpusKind kind, uint64_t seed, const CorpusSize& size) {
  if (size.frame_width < 64 || size.frame_height < 48 || size.poses_min < 2 || size.poses_max < size.poses_min || size.lines < 1)
    return Error(ErrorCode::kInvalidArgument, "corpus size: frame at least 64 x 48, at least 2 poses, at least 1 line");
  Rng rng(seed * 7919 + static_cast<uint64_t>(kind) * 104729 + 1);
  CorpusSession s;
  s.kind = kind;
  s.seed = seed;
  s.lines_per_capture = size.lines;
  const bool rotated = kind == CorpusKind::kRotated;

  // Line-scan camera: a 2048- or 4096-pixel sensor; the pattern spans 30-55 % of it. Frame camera:
  // its field of view holds the pattern at every distance, and the markers' squares are at least
  // 8 px at the farthest (a small frame camera gets the larger pattern and a shorter line lens).
  SimulatedRig& rig = s.rig;
  LineScanIntrinsics& in = rig.line_camera.intrinsics;
  const int W = size.frame_width, H = size.frame_height;
  double d_near = 0, d_far = 0, fx = 0;
  for (int attempt = 0;; ++attempt) {
    rig.pattern = uniform(rng, 0, 1) < 0.5 ? Pattern::paper_simulation() : Pattern::paper_real();
    in.sensor_pixels = uniform(rng, 0, 1) < 0.75 ? 2048 : 4096;
    in.f = in.sensor_pixels * uniform(rng, 1.8, 3.2);
    fx = W * uniform(rng, 0.75, 1.05);
    const double extent = rig.pattern.height();
    d_near = in.f * extent / (0.55 * in.sensor_pixels);
    d_far = in.f * extent / (0.3 * in.sensor_pixels);
    if (fx * rig.pattern.marker_size / d_far >= 8.0) break;
    if (attempt == 1000) return Error(ErrorCode::kInvalidArgument, "corpus size: the frame camera is too small for the pattern's markers");
  }
  in.v0 = 0.5 * in.sensor_pixels * (1.0 + uniform(rng, -0.06, 0.06));
  if (rotated) {
    in.distortion = LineDistortion::kK1;
    in.k = {0.0, (uniform(rng, 0, 1) < 0.5 ? -1.0 : 1.0) * uniform(rng, 0.03, 0.1), 0.0, 0.0};
  }
  rig.frame_camera = FrameCamera::pinhole(W, H, fx, fx * uniform(rng, 0.998, 1.002), 0.5 * (W - 1) + uniform(rng, -0.02, 0.02) * W,
                                          0.5 * (H - 1) + uniform(rng, -0.02, 0.02) * H);
  auto& fp = rig.frame_camera.params;
  for (int attempt = 0;; ++attempt) {
    if (rotated) {
      fp[FrameCamera::kK1] = uniform(rng, -0.25, -0.08);
      fp[FrameCamera::kK2] = uniform(rng, 0.0, 0.08);
      fp[FrameCamera::kP1] = uniform(rng, -5e-4, 5e-4);
      fp[FrameCamera::kP2] = uniform(rng, -5e-4, 5e-4);
    } else {
      fp[FrameCamera::kK1] = uniform(rng, -0.08, 0.02);
    }
    // A real lens maps its whole field one to one: monotonic well beyond the image corners.
    if (lens_monotonic(rig.frame_camera, 1.3)) break;
    if (attempt == 100) return Error(ErrorCode::kInternal, "corpus: no monotonic frame lens found");
  }
  // Rig: converging on the middle distance, 6-15 cm apart; the rotated rig's line camera rolled ~90 deg.
  const double roll = rotated ? (uniform(rng, 0, 1) < 0.5 ? -90.0 : 90.0) + uniform(rng, -10, 10) : uniform(rng, -2, 2);
  rig.line_camera.line_from_frame = converging_line_from_frame(rng, 0.5 * (d_near + d_far), uniform(rng, 0.06, 0.15), roll);

  ImageFormation formation = ImageFormation::kExactGaussian;
  if (kind == CorpusKind::kBlurAfter) formation = ImageFormation::kBlurAfterPixel;
  if (kind == CorpusKind::kSupersampled) formation = ImageFormation::kSupersampled;
  if (kind == CorpusKind::kDefocus) formation = ImageFormation::kDefocusDisk;
  s.frame_imaging = random_imaging(rng, formation);
  s.line_imaging = random_imaging(rng, formation);
  s.frame_imaging.subsamples = formation == ImageFormation::kSupersampled ? 4 : 3;
  s.line_imaging.subsamples = 8;
  if (kind == CorpusKind::kBits12) {
    s.line_imaging.bits = 12;
    s.frame_imaging.bits = seed % 2 ? 12 : 8;
  }

  // Poses: edges spread over the sensor (one stratum of sensor positions per pose), tilts of both
  // signs, turns, distances over the range.
  const int n = size.poses_min + static_cast<int>(rng() % static_cast<uint64_t>(size.poses_max - size.poses_min + 1));
  std::vector<double> strata;
  for (int i = 0; i < n; ++i) strata.push_back(-0.7 + 1.4 * (i + 0.5) / n);
  std::shuffle(strata.begin(), strata.end(), rng);
  for (int i = 0; i < n; ++i) {
    bool found = false;
    for (int attempt = 0; attempt < 400 && !found; ++attempt) {
      const double spread = attempt < 200 ? 0.7 / n : 0.7;
      const double sensor = std::clamp(strata[static_cast<size_t>(i)] + uniform(rng, -spread, spread), -0.75, 0.75);
      const double tilt = (i % 2 ? -1.0 : 1.0) * uniform(rng, 5, 45);
      const Rigid3d T = candidate_pose(rig.line_camera, rig.pattern, uniform(rng, d_near, d_far), tilt, uniform(rng, -20, 20),
                                       uniform(rng, 0.3, 0.7), sensor);
      if (!usable_pose(rig, T)) continue;
      CorpusPose pose;
      pose.id = detail::strprintf("p%02d", i + 1);
      pose.frame_from_pattern = T;
      found = true;
      s.poses.push_back(pose);
    }
    if (!found)
      return Error(ErrorCode::kDegenerate, detail::strprintf("corpus %s seed %llu: no usable pose found for pose %d", to_string(kind),
                                                             static_cast<unsigned long long>(seed), i + 1));
  }
  if (kind == CorpusKind::kHiddenMarker) {
    // One pose with one marker under the hand, chosen so that the hand stays off the view plane's cut.
    bool placed = false;
    for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
      CorpusPose& pose = s.poses[rng() % s.poses.size()];
      const PatternMarker& m = rig.pattern.markers[rng() % rig.pattern.markers.size()];
      const Occluder hand = hand_over(rig.pattern, m);
      const Rigid3d lp = rig.line_camera.line_from_frame * pose.frame_from_pattern;
      const Eigen::Matrix3d R = lp.rotation_matrix();
      auto cut = cut_pattern_with_plane(rig.pattern, Eigen::Vector4d(R(0, 0), R(0, 1), R(0, 2), lp.translation.x()));
      if (!cut || !clear_of_cut(hand, cut->line)) continue;
      pose.occluders.push_back(hand);
      pose.hidden_markers.push_back(m.id);
      pose.id += "h";
      placed = true;
    }
    if (!placed) return Error(ErrorCode::kDegenerate, "corpus hidden-marker: no pose where the hand stays off the scan line");
  }
  s.description = detail::strprintf(
      "%s (seed %llu): %d poses; line f %.0f px, v0 %.1f px, k1 %.4f, %d px, %s blur %.2f px, %d-bit; frame %dx%d fx %.0f, k1 %.3f, "
      "%s blur %.2f px, %d-bit",
      to_string(kind), static_cast<unsigned long long>(seed), n, in.f, in.v0, in.k[1], in.sensor_pixels, to_string(s.line_imaging.formation),
      s.line_imaging.blur_px, s.line_imaging.bits, W, H, fx, fp[FrameCamera::kK1], to_string(s.frame_imaging.formation),
      s.frame_imaging.blur_px, s.frame_imaging.bits);
  return s;
}

Expected<ViewObservations> corpus_truth(const CorpusSession& session, const CorpusPose& pose) {
  const SimulatedRig& rig = session.rig;
  ViewObservations v;
  v.id = pose.id;
  for (const auto& m : rig.pattern.markers) {
    if (std::find(pose.hidden_markers.begin(), pose.hidden_markers.end(), m.id) != pose.hidden_markers.end()) continue;
    const Eigen::Vector3d x = pose.frame_from_pattern * Eigen::Vector3d(m.centre.x(), m.centre.y(), 0.0);
    if (!(x.z() > 0)) continue;
    v.markers.push_back({m.id, rig.frame_camera.project(x), Eigen::Matrix2d::Zero()});
  }
  const Rigid3d lp = rig.line_camera.line_from_frame * pose.frame_from_pattern;
  const Eigen::Matrix3d R = lp.rotation_matrix();
  auto cut = cut_pattern_with_plane(rig.pattern, Eigen::Vector4d(R(0, 0), R(0, 1), R(0, 2), lp.translation.x()));
  if (!cut) return cut.error().with_context(pose.id);
  for (size_t i = 0; i < cut->points.size(); ++i) {
    const Eigen::Vector3d x = lp * Eigen::Vector3d(cut->points[i].x(), cut->points[i].y(), 0.0);
    v.edges.push_back({static_cast<int>(i) + 1, rig.line_camera.intrinsics.project_normalised(x.y() / x.z()), 0.0});
  }
  return v;
}

namespace {

nlohmann::json imaging_json(const CorpusImaging& im) {
  return {{"formation", to_string(im.formation)}, {"blur_px", im.blur_px}, {"subsamples", im.subsamples},
          {"full_well_electrons", im.full_well_electrons}, {"read_noise_electrons", im.read_noise_electrons},
          {"significant_bits", im.bits}, {"white", im.white}, {"black", im.black}, {"background", im.background},
          {"illumination_gradient", im.illumination_gradient}};
}

}  // namespace

Status write_corpus_session(const CorpusSession& s, const std::filesystem::path& directory) {
  const SimulatedRig& rig = s.rig;
  SessionManifest manifest;
  manifest.created_utc = "2026-12-20T00:00:00Z";  // fixed: a regenerated session is byte-identical
  manifest.software_version = "lscal-corpus";
  manifest.capture.line_width_px = rig.line_camera.intrinsics.sensor_pixels;
  manifest.capture.lines_per_capture = s.lines_per_capture;
  manifest.capture.frame_width_px = rig.frame_camera.width;
  manifest.capture.frame_height_px = rig.frame_camera.height;
  manifest.capture.bit_depth = s.line_imaging.bits == 8 ? 8 : 16;
  // Significant bits (format version 2): what a Mono12 camera's driver knows and the PNG does not.
  auto significant = [](const CorpusImaging& im) { return im.bits == 8 || im.bits == 16 ? 0 : im.bits; };
  manifest.capture.line_significant_bits = significant(s.line_imaging);
  manifest.capture.frame_significant_bits = significant(s.frame_imaging);
  manifest.capture.trigger = "corpus";
  RigFile rf;
  rf.rig_id = std::string("corpus-") + to_string(s.kind) + "-" + std::to_string(s.seed);
  rf.frame_camera = rig.frame_camera;
  rf.line_sensor_pixels = rig.line_camera.intrinsics.sensor_pixels;
  // Data-sheet values: close to, not equal to, the truth.
  rf.nominal_f_px = std::round(rig.line_camera.intrinsics.f / 100.0) * 100.0;
  rf.nominal_v0_px = 0.5 * rig.line_camera.intrinsics.sensor_pixels;
  auto writer = SessionWriter::create(directory, manifest, rf, rig.pattern);
  if (!writer) return writer.error();

  nlohmann::json truth = {{"format", "lscal-corpus-truth"},
                          {"kind", to_string(s.kind)},
                          {"seed", s.seed},
                          {"description", s.description},
                          {"frame_camera", to_json(rig.frame_camera)},
                          {"line_camera", to_json(rig.line_camera)},
                          {"frame_imaging", imaging_json(s.frame_imaging)},
                          {"line_imaging", imaging_json(s.line_imaging)},
                          {"lines_per_capture", s.lines_per_capture},
                          {"poses", nlohmann::json::array()}};
  const uint64_t noise_seed = s.noise_seed ? s.noise_seed : s.seed;
  if (s.noise_seed) truth["noise_seed"] = s.noise_seed;
  for (size_t i = 0; i < s.poses.size(); ++i) {
    const CorpusPose& p = s.poses[i];
    auto frame = corpus_render_frame(rig.frame_camera, rig.pattern, p.frame_from_pattern, p.occluders, s.frame_imaging, noise_seed * 1000 + 2 * i);
    if (!frame) return frame.error().with_context(p.id + " frame image");
    auto line = corpus_render_line(rig.line_camera, rig.pattern, p.frame_from_pattern, p.occluders, s.lines_per_capture, s.line_imaging,
                                   noise_seed * 1000 + 2 * i + 1);
    if (!line) return line.error().with_context(p.id + " line capture");
    PoseRecord rec;
    rec.id = p.id;
    rec.trigger_sequence = i + 1;
    rec.line_camera_id = "corpus-line";
    rec.frame_camera_id = "corpus-frame";
    rec.line_significant_bits = significant(s.line_imaging);
    rec.frame_significant_bits = significant(s.frame_imaging);
    if (!p.hidden_markers.empty()) rec.note = "a hand hides marker " + std::to_string(p.hidden_markers[0]);
    if (Status st = writer->add_pose(rec, *frame, *line); !st) return st;
    auto t = corpus_truth(s, p);
    if (!t) return t.error();
    nlohmann::json pj = {{"id", p.id}, {"frame_from_pattern", to_json(p.frame_from_pattern)}, {"hidden_markers", p.hidden_markers},
                         {"markers", nlohmann::json::array()}, {"edges", nlohmann::json::array()}};
    for (const auto& m : t->markers) pj["markers"].push_back({{"id", m.id}, {"pixel", {m.pixel.x(), m.pixel.y()}}});
    for (const auto& e : t->edges) pj["edges"].push_back({{"line", e.line}, {"v", e.v}});
    truth["poses"].push_back(pj);
  }
  return write_file_atomically(directory / "truth.json", truth.dump(1) + "\n");
}

}  // namespace lscal
