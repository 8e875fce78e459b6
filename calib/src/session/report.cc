#include "lscal/calib/session/report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/strprintf.h"

namespace lscal {

using detail::strprintf;

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "&ndash;";
  return strprintf("%.*g", digits, v);
}

// Round axis ticks covering [lo, hi].
std::vector<double> ticks(double lo, double hi, int want = 5) {
  const double span = hi - lo;
  if (!(span > 0)) return {lo};
  const double raw = span / want;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double x = std::ceil(lo / step) * step; x <= hi + 1e-9 * span; x += step) t.push_back(std::abs(x) < 1e-12 * step ? 0.0 : x);
  return t;
}

// An x-y plot area with linear axes, written as SVG elements.
class Plot {
 public:
  Plot(int width, int height, double x0, double x1, double y0, double y1, std::string xlabel, std::string ylabel)
      : w_(width), h_(height), xlabel_(std::move(xlabel)), ylabel_(std::move(ylabel)) {
    if (!(x1 > x0)) x0 -= 1, x1 += 1;
    if (!(y1 > y0)) y0 -= 1, y1 += 1;
    x0_ = x0, x1_ = x1, y0_ = y0, y1_ = y1;
  }
  double X(double x) const { return kLeft + (x - x0_) / (x1_ - x0_) * (w_ - kLeft - kRight); }
  double Y(double y) const { return h_ - kBottom - (y - y0_) / (y1_ - y0_) * (h_ - kTop - kBottom); }
  void add(const std::string& element) { body_ += element + "\n"; }
  void hide_x_ticks() { x_ticks_ = false; }
  void line(double xa, double ya, double xb, double yb, const char* style) {
    add(strprintf("<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' style='%s'/>", X(xa), Y(ya), X(xb), Y(yb), style));
  }
  void polyline(const std::vector<double>& x, const std::vector<double>& y, const char* style) {
    std::string pts;
    for (size_t i = 0; i < x.size(); ++i) pts += strprintf("%.1f,%.1f ", X(x[i]), Y(y[i]));
    add("<polyline fill='none' style='" + std::string(style) + "' points='" + pts + "'/>");
  }
  void text(double x, double y, const std::string& s, const char* extra = "") {
    add(strprintf("<text x='%.1f' y='%.1f' font-size='11' %s>", X(x), Y(y), extra) + esc(s) + "</text>");
  }
  std::string svg() const {
    std::ostringstream o;
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w_ << "' height='" << h_ << "' viewBox='0 0 " << w_ << " " << h_
      << "' font-family='sans-serif'>\n";
    o << strprintf("<rect x='%d' y='%d' width='%d' height='%d' fill='#fbfbfb' stroke='#999'/>\n", kLeft, kTop,
                   w_ - kLeft - kRight, h_ - kTop - kBottom);
    for (double t : x_ticks_ ? ticks(x0_, x1_) : std::vector<double>{})
      o << strprintf("<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='#999'/><text x='%.1f' y='%d' font-size='10' "
                     "text-anchor='middle'>%s</text>\n", X(t), h_ - kBottom, X(t), h_ - kBottom + 4, X(t), h_ - kBottom + 15,
                     num(t, 4).c_str());
    for (double t : ticks(y0_, y1_))
      o << strprintf("<line x1='%d' y1='%.1f' x2='%d' y2='%.1f' stroke='#999'/><text x='%d' y='%.1f' font-size='10' "
                     "text-anchor='end'>%s</text>\n", kLeft - 4, Y(t), kLeft, Y(t), kLeft - 6, Y(t) + 3, num(t, 4).c_str());
    o << strprintf("<text x='%d' y='%d' font-size='11' text-anchor='middle'>%s</text>\n", (kLeft + w_ - kRight) / 2, h_ - 4,
                   esc(xlabel_).c_str());
    o << strprintf("<text x='12' y='%d' font-size='11' text-anchor='middle' transform='rotate(-90 12 %d)'>%s</text>\n",
                   (kTop + h_ - kBottom) / 2, (kTop + h_ - kBottom) / 2, esc(ylabel_).c_str());
    o << body_ << "</svg>\n";
    return o.str();
  }

 private:
  static constexpr int kLeft = 62, kRight = 14, kTop = 12, kBottom = 36;
  int w_, h_;
  double x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
  std::string xlabel_, ylabel_, body_;
  bool x_ticks_ = true;
};

std::string parameter_table(const CalibrationResult& r) {
  std::string o = "<table><tr><th>parameter</th><th>value</th><th>&plusmn; &sigma;</th><th>unit</th></tr>\n";
  const ParameterCovariance& p = r.parameters;
  for (size_t i = 0; i < p.names.size(); ++i)
    o += "<tr><td>" + esc(p.names[i]) + "</td><td class='n'>" + num(p.values[static_cast<Eigen::Index>(i)], 9) +
         "</td><td class='n'>" + num(p.stddev(p.names[i]), 3) + "</td><td>" + esc(p.units[i]) + "</td></tr>\n";
  return o + "</table>\n";
}

std::string correlation_svg(const ParameterCovariance& p) {
  if (!p.valid) return "<p>The covariance could not be computed.</p>";
  const Eigen::MatrixXd c = p.correlation();
  const int n = static_cast<int>(c.rows()), cell = 34, left = 60, top = 60;
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << left + n * cell + 10 << "' height='" << top + n * cell + 10
    << "' font-family='sans-serif'>\n";
  for (int i = 0; i < n; ++i) {
    const std::string name = esc(p.names[static_cast<size_t>(i)]);
    o << strprintf("<text x='%d' y='%d' font-size='11' text-anchor='end'>%s</text>", left - 4, top + i * cell + cell / 2 + 4, name.c_str());
    o << strprintf("<text x='%d' y='%d' font-size='11' transform='rotate(-45 %d %d)'>%s</text>\n", left + i * cell + cell / 2,
                   top - 6, left + i * cell + cell / 2, top - 6, name.c_str());
    for (int j = 0; j < n; ++j) {
      const double v = c(i, j);
      const int a = static_cast<int>(std::round(255 * (1 - std::min(1.0, std::abs(v)))));
      const std::string fill = v >= 0 ? strprintf("rgb(255,%d,%d)", a, a) : strprintf("rgb(%d,%d,255)", a, a);
      o << strprintf("<rect x='%d' y='%d' width='%d' height='%d' fill='%s' stroke='#ccc'/><text x='%d' y='%d' font-size='9' "
                     "text-anchor='middle'>%.2f</text>\n", left + j * cell, top + i * cell, cell, cell, fill.c_str(),
                     left + j * cell + cell / 2, top + i * cell + cell / 2 + 3, v);
    }
  }
  o << "</svg>\n";
  return o.str();
}

std::string view_bars_svg(const RobustCalibration& c) {
  if (c.tests.empty()) return "<p>No per-view tests.</p>";
  double ymax = 0;
  for (const auto& t : c.tests) ymax = std::max({ymax, t.chi2 / std::max(1, t.residuals), t.threshold / std::max(1, t.residuals)});
  const double n = static_cast<double>(c.tests.size());
  Plot p(std::max(420, 60 * static_cast<int>(c.tests.size()) + 80), 300, 0, n, 0, ymax * 1.1, "view",
         "chi-square per residual");
  p.hide_x_ticks();
  for (size_t i = 0; i < c.tests.size(); ++i) {
    const ViewTest& t = c.tests[i];
    const double x = static_cast<double>(i), per = t.chi2 / std::max(1, t.residuals), thr = t.threshold / std::max(1, t.residuals);
    p.add(strprintf("<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='%s'><title>%s: chi2 %.2f over %d residuals, threshold %.2f</title></rect>",
                    p.X(x + 0.15), p.Y(per), p.X(x + 0.85) - p.X(x + 0.15), p.Y(0) - p.Y(per),
                    t.rejected ? "#d62728" : "#1f77b4", esc(t.view_id).c_str(), t.chi2, t.residuals, t.threshold));
    p.line(x + 0.05, thr, x + 0.95, thr, "stroke:#000;stroke-width:2;stroke-dasharray:5,3");
    p.text(x + 0.5, 0, t.view_id + (t.rejected ? " (rejected)" : ""),
           t.rejected ? "text-anchor='middle' dy='14' fill='#d62728' font-weight='bold'" : "text-anchor='middle' dy='14'");
  }
  return p.svg() + "<p class='legend'>Bars: each view's chi-square divided by its number of residuals (1 = residuals as "
                   "large as the stated noise). Dashed line: the view's rejection threshold. Red: rejected.</p>\n";
}

std::string residuals_along_v_svg(const CalibrationResult& r, int sensor_pixels) {
  std::vector<double> v, e;
  for (const auto& view : r.views)
    for (size_t i = 0; i < view.edge_px.size() && i < view.edge_v.size(); ++i) v.push_back(view.edge_v[i]), e.push_back(view.edge_px[i]);
  if (v.empty()) return "<p>No edge residuals.</p>";
  const double emax = std::max(1e-6, std::abs(*std::max_element(e.begin(), e.end(), [](double a, double b) { return std::abs(a) < std::abs(b); })));
  Plot p(720, 280, 0, sensor_pixels > 0 ? sensor_pixels : *std::max_element(v.begin(), v.end()), -1.15 * emax, 1.15 * emax,
         "sensor coordinate v (px)", "edge residual (px)");
  p.line(0, 0, sensor_pixels > 0 ? sensor_pixels : *std::max_element(v.begin(), v.end()), 0, "stroke:#888");
  for (size_t i = 0; i < v.size(); ++i) p.add(strprintf("<circle cx='%.1f' cy='%.1f' r='2.5' fill='#1f77b4'/>", p.X(v[i]), p.Y(e[i])));
  return p.svg() + "<p class='legend'>Predicted minus observed v of every edge of the accepted views. A trend along v is "
                   "distortion the chosen model leaves over.</p>\n";
}

std::string coverage_svg(const std::vector<PoseGeometry>& g) {
  if (g.empty()) return "<p>No pose geometry.</p>";
  double d0 = 1e9, d1 = -1e9;
  for (const auto& p : g) d0 = std::min(d0, p.depth_m), d1 = std::max(d1, p.depth_m);
  const double pad = std::max(0.05, 0.1 * (d1 - d0));
  Plot p(520, 320, 0, 60, d0 - pad, d1 + pad, "tilt of the pattern to the line camera's axis (deg)", "distance (m)");
  for (const auto& q : g) {
    p.add(strprintf("<circle cx='%.1f' cy='%.1f' r='5' fill='%s'/>", p.X(std::min(60.0, q.tilt_deg)), p.Y(q.depth_m),
                    q.accepted ? "#1f77b4" : "#d62728"));
    p.text(std::min(60.0, q.tilt_deg) + 1, q.depth_m, q.view_id, "dx='4' dy='4'");
  }
  return p.svg() + "<p class='legend'>Each pose's tilt and distance (blue: used, red: rejected). Good sessions spread "
                   "over both axes.</p>\n";
}

std::string profile_svg(const ReportPose& pose) {
  if (pose.profile.empty()) return "<p>No profile stored for this pose.</p>";
  const double lo = *std::min_element(pose.profile.begin(), pose.profile.end());
  const double hi = *std::max_element(pose.profile.begin(), pose.profile.end());
  Plot p(720, 200, 0, static_cast<double>(pose.profile.size()), lo - 0.05 * (hi - lo), hi + 0.15 * (hi - lo),
         "sensor coordinate v (px)", "mean DN");
  std::vector<double> x(pose.profile.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  p.polyline(x, pose.profile, "stroke:#333;stroke-width:1");
  for (const auto& e : pose.edges) {
    p.line(e.v, lo, e.v, hi, "stroke:#d62728;stroke-width:1.5");
    p.text(e.v, hi + 0.08 * (hi - lo), "L" + std::to_string(e.line), "text-anchor='middle' fill='#d62728'");
  }
  return p.svg();
}

// The page's head and style, shared by the calibration and the verification reports.
std::string page_head(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>" + esc(title) +
         "</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1100px;color:#222}"
         "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px}td.n{text-align:right;"
         "font-family:monospace}.ok{color:#2a7d2a;font-weight:bold}.bad{color:#c62828;font-weight:bold}"
         ".warn{background:#fff4e0;border-left:4px solid #f0a000;padding:6px 10px;margin:6px 0}"
         ".legend{color:#555;font-size:90%}h2{border-bottom:1px solid #ddd;margin-top:28px}</style></head><body>\n";
}

std::string test_row(const VerificationTest& t) {
  if (!t.made) return "<tr><td>" + esc(t.name) + "</td><td colspan='4'>not made</td><td>&ndash;</td></tr>\n";
  return "<tr><td>" + esc(t.name) + "</td><td class='n'>" + num(t.statistic) + "</td><td class='n'>" + std::to_string(t.dof) +
         "</td><td class='n'>" + num(t.threshold) + "</td><td class='n'>" + num(t.p_value, 3) + "</td><td class='" +
         (t.rejected ? "bad'>rejects" : "ok'>accepts") + "</td></tr>\n";
}

}  // namespace

std::string verification_section_html(const VerificationResult& v) {
  std::ostringstream o;
  const char* cls = v.verdict == Verdict::kPass ? "ok" : "bad";
  o << "<h2>Verification</h2>\n<p>Verdict: <span class='" << cls << "'>" << to_string(v.verdict) << "</span>. " << esc(v.summary)
    << "</p>\n";
  o << "<table><tr><th>test</th><th>&chi;&sup2;</th><th>dof</th><th>threshold</th><th>p</th><th>result</th></tr>\n"
    << test_row(v.residual_test) << test_row(v.drift_test) << "</table>\n";
  o << "<p class='legend'>Each test at " << num(50 * v.alpha, 3) << " %, the verdict at " << num(100 * v.alpha, 3)
    << " %. Shift: the change of that parameter alone that explains the new poses best, with its &sigma; (the new poses' noise "
       "and the stored covariance together); detectable: the shift found with 80 % power.</p>\n";
  o << "<table><tr><th>parameter</th><th>stored</th><th>&plusmn; &sigma;</th><th>shift</th><th>&plusmn; &sigma;</th><th>z</th>"
       "<th>detectable</th><th>unit</th></tr>\n";
  for (const ParameterCheck& c : v.parameters) {
    const bool moved = v.moved && *v.moved == c.name;
    o << "<tr><td>" << (moved ? "<b>" + esc(c.name) + "</b>" : esc(c.name)) << "</td><td class='n'>" << num(c.stored, 9)
      << "</td><td class='n'>" << num(c.stored_sigma, 3) << "</td>";
    if (c.testable)
      o << "<td class='n'>" << num(c.shift, 3) << "</td><td class='n'>" << num(c.shift_sigma, 3) << "</td><td class='n"
        << (moved ? " bad" : "") << "'>" << num(c.z, 3) << "</td><td class='n'>" << num(c.detectable_shift, 3) << "</td>";
    else
      o << "<td colspan='4'>not testable from these poses</td>";
    o << "<td>" << esc(c.unit) << "</td></tr>\n";
  }
  o << "</table>\n<table><tr><th>pose</th><th>residuals</th><th>&chi;&sup2;</th><th>edge RMS (px)</th><th>marker RMS (px)</th></tr>\n";
  for (const VerifiedView& w : v.views)
    o << "<tr><td>" << esc(w.id) << "</td><td class='n'>" << w.residuals << "</td><td class='n'>" << num(w.chi2) << "</td><td class='n'>"
      << num(w.edge_rms_px) << "</td><td class='n'>" << num(w.marker_rms_px) << "</td></tr>\n";
  o << "</table>\n";
  for (const SkippedView& sk : v.skipped) o << "<div class='warn'>Pose " << esc(sk.id) << " not used: " << esc(sk.reason) << "</div>\n";
  return o.str();
}

std::string render_verification_html(const VerificationRecord& rec) {
  std::ostringstream o;
  o << page_head("lscal verification: " + rec.session);
  o << "<h1>Verification: " << esc(rec.session) << "</h1>\n<p>Rig <b>" << esc(rec.rig_id) << "</b>, tested against "
    << esc(rec.rig_file) << (rec.calibrated_utc.empty() ? "" : " (calibrated " + esc(rec.calibrated_utc) + ")") << ". lscal "
    << esc(rec.software_version) << ", " << esc(rec.created_utc) << ".</p>\n";
  o << verification_section_html(rec.result) << "</body></html>\n";
  return o.str();
}

namespace {

// One table row: a quantity of both estimators, value +- sigma scaled to `unit`.
std::string motion_row(const char* key, const std::string& label, const Quantity& joint, const Quantity* frames, double scale,
                       const char* unit, int digits) {
  auto cell = [&](const Quantity* q) -> std::string {
    if (!q || !std::isfinite(q->value)) return "<td class='n'>&ndash;</td>";
    std::string c = "<td class='n'>" + strprintf("%.*f", digits, q->value * scale);
    // Two significant digits: a sigma can be far below the value's last printed digit.
    if (std::isfinite(q->sigma)) c += " &plusmn; " + strprintf("%.2g", q->sigma * scale);
    return c + "</td>";
  };
  return std::string("<tr data-quantity='") + key + "'><td>" + label + "</td>" + cell(&joint) + cell(frames) + "<td>" + unit +
         "</td></tr>\n";
}

std::string estimator_line(const MotionCalibration& m) {
  std::string groups;
  if (!m.residuals.scan.empty()) groups += strprintf("scan corners %.4g px, ", m.residuals.scan_rms);
  if (!m.residuals.edges.empty()) groups += strprintf("scan edges %.4g px, ", m.residuals.edge_rms);
  return strprintf("<b>%s</b>: %s, %d iterations, &chi;&sup2;/dof %.3g; residuals RMS: %sframe points %.4g px.", esc(m.estimator).c_str(),
                   m.success ? "<span class='ok'>converged</span>" : "<span class='bad'>FAILED</span>", m.iterations,
                   m.degrees_of_freedom > 0 ? m.chi2 / m.degrees_of_freedom : 0.0, groups.c_str(), m.residuals.frame_rms);
}

}  // namespace

std::string motion_section_html(const ReportMotion& r) {
  std::ostringstream o;
  o << "<h2>Motion: " << esc(r.scan) << "</h2>\n";
  const MotionCalibration& j = r.joint;
  auto jo = motion_outputs(j, r.outputs);
  if (!jo) {
    o << "<div class='warn'>The motion outputs could not be computed: " << esc(jo.error().message) << "</div>\n";
    return o.str();
  }
  std::optional<MotionOutputs> fo;
  if (r.frames_only) {
    auto f = motion_outputs(*r.frames_only, r.outputs);
    if (f) fo = *f;
  }
  if (!r.frame_pairing.empty()) o << "<p>Trigger frames: " << esc(r.frame_pairing) << ".</p>\n";
  o << "<p>" << estimator_line(j) << "</p>\n";
  if (r.frames_only) o << "<p>" << estimator_line(*r.frames_only) << "</p>\n";
  if (!j.success) o << "<div class='warn'>The joint estimate did not converge: " << esc(j.message) << "</div>\n";
  const MotionOutputs* f = fo ? &*fo : nullptr;
  o << "<table><tr><th>quantity</th><th>joint</th><th>frames only</th><th>unit</th></tr>\n";
  const char* axis[3] = {"V_x", "V_y", "V_z"};
  for (int i = 0; i < 3; ++i)
    o << motion_row(axis[i], strprintf("V<sub>%c</sub>", "xyz"[i]), jo->velocity_mm_per_line[i], f ? &f->velocity_mm_per_line[i] : nullptr,
                    1, "mm/line", 7);
  o << motion_row("speed", "|V|", jo->speed_mm_per_line, f ? &f->speed_mm_per_line : nullptr, 1, "mm/line", 7);
  o << motion_row("along_track", "along-track pixel on the target", jo->along_track_mm_per_line,
                  f ? &f->along_track_mm_per_line : nullptr, 1, "mm/line", 7);
  o << motion_row("across_track", "across-track pixel on the target", jo->across_track_mm_per_px,
                  f ? &f->across_track_mm_per_px : nullptr, 1, "mm/px", 7);
  if (r.outputs.working_distance_m > 0)
    o << motion_row("across_track_at_distance", "across-track pixel at " + num(r.outputs.working_distance_m, 4) + " m",
                    jo->across_track_at_distance_mm_per_px, f ? &f->across_track_at_distance_mm_per_px : nullptr, 1, "mm/px", 7);
  o << motion_row("shear", "shear (V against the view-plane normal)", jo->shear_deg, f ? &f->shear_deg : nullptr, 1, "deg", 4);
  if (r.outputs.clock.kind == LineClock::Kind::kTime) {
    o << motion_row("line_rate", "line rate for square pixels at " + num(r.outputs.speed_m_per_s, 5) + " m/s",
                    jo->square_pixel_line_rate_hz, f ? &f->square_pixel_line_rate_hz : nullptr, 1, "Hz", 1);
  } else {
    o << motion_row("along_track_per_tick", "along-track travel per encoder pulse (" + std::to_string(r.outputs.clock.encoder_divider) +
                                                " per line)",
                    jo->along_track_mm_per_tick, f ? &f->along_track_mm_per_tick : nullptr, 1, "mm/pulse", 7);
    o << motion_row("encoder_divider", "encoder divider for square pixels", jo->square_pixel_encoder_divider,
                    f ? &f->square_pixel_encoder_divider : nullptr, 1, "ticks/line", 3);
  }
  o << "</table>\n";
  if (r.outputs.clock.kind == LineClock::Kind::kEncoder)
    o << strprintf("<p>Set the encoder divider to <b>%d</b> (along/across %.4f with it).</p>\n", jo->encoder_divider, jo->encoder_aspect);
  else if (std::isfinite(jo->square_pixel_line_rate_hz.value))
    o << strprintf("<p>Set the line rate to <b>%.1f Hz</b> for square pixels at %.5g m/s.</p>\n", jo->square_pixel_line_rate_hz.value,
                   r.outputs.speed_m_per_s);
  std::string groups;
  if (!j.residuals.scan.empty()) groups += strprintf("scan corners %.4g px (%zu), ", r.options.scan_sigma_px, j.residuals.scan.size());
  if (!j.residuals.edges.empty()) groups += strprintf("scan edges %.4g px (%zu), ", r.options.edge_sigma_px, j.residuals.edges.size());
  o << strprintf("<p>Noise %s: %sframe points %.4g px per coordinate.</p>\n",
                 r.noise_estimated ? "estimated from the joint fit's residuals" : "as stated", groups.c_str(), r.options.frame_sigma_px);
  o << "<p class='legend'>Pixel sizes at the sensor coordinate " << num(std::isfinite(r.outputs.v_px) ? r.outputs.v_px : j.geometry.intrinsics.v0, 6)
    << " px on the calibrated target plane. The &sigma; are conditional on the static calibration (f, v0, distortion, "
       "line_from_frame held fixed) unless the joint estimate refined the line intrinsics; the frames-only &sigma; assumes "
       "independent frame-corner errors.</p>\n";
  if (!r.plane_file.empty()) o << "<p>Plane file: <code>" << esc(r.plane_file) << "</code></p>\n";
  if (!r.rectified_image.empty()) {
    o << "<p>Rectified scan: <code>" << esc(r.rectified_image) << "</code>";
    if (!r.sigma_map.empty()) o << ", its position &sigma; map: <code>" << esc(r.sigma_map) << "</code>";
    o << "</p>\n";
  } else {
    o << "<p>No rectified scan (<code>lscal rectify SCAN --rig RIG --plane PLANE --pixel MM --out metric.png</code>).</p>\n";
  }
  return o.str();
}

std::string render_motion_report_html(const std::string& title, const std::vector<ReportMotion>& motions) {
  std::ostringstream o;
  o << page_head("lscal motion report: " + title) << "<h1>Motion calibration: " << esc(title) << "</h1>\n";
  for (const ReportMotion& m : motions) o << motion_section_html(m);
  o << "</body></html>\n";
  return o.str();
}

std::string render_report_html(const SessionResult& s, const std::vector<ReportPose>& poses, const std::vector<ReportMotion>& motions) {
  const CalibrationResult& r = s.calibration.result;
  const LineScanIntrinsics& in = r.state.camera.intrinsics;
  std::ostringstream o;
  o << page_head("lscal calibration report: " + s.session);
  o << "<h1>Line-scan calibration: " << esc(s.session) << "</h1>\n";
  o << "<p>Rig <b>" << esc(s.rig_id) << "</b>, " << s.num_poses << " poses recorded, " << s.calibration.accepted.size()
    << " used, " << s.calibration.rejected.size() << " rejected. Estimator <b>" << esc(r.estimator)
    << "</b>, distortion model <b>" << esc(std::string(to_string(in.distortion))) << "</b>. lscal " << esc(s.software_version)
    << ", " << esc(s.created_utc) << ".</p>\n";
  o << "<p>Result: <span class='" << (s.quality_passed ? "ok'>passed its quality checks" : "bad'>FAILED its quality checks")
    << "</span>. f = " << num(in.f, 8) << " &plusmn; " << num(r.parameters.stddev("f"), 3) << " px, v0 = " << num(in.v0, 8)
    << " &plusmn; " << num(r.parameters.stddev("v0"), 3) << " px.</p>\n";

  o << "<h2>Warnings</h2>\n";
  if (s.warnings.empty()) o << "<p>None.</p>\n";
  for (const auto& w : s.warnings) o << "<div class='warn'>" << esc(w) << "</div>\n";

  o << "<h2>Quality checks</h2>\n<table><tr><th>check</th><th>result</th><th>detail</th></tr>\n";
  for (const auto& q : s.quality)
    o << "<tr><td>" << esc(q.name) << "</td><td class='" << (q.passed ? "ok'>pass" : "bad'>fail") << "</td><td>"
      << esc(q.detail) << "</td></tr>\n";
  o << "</table>\n";

  o << "<h2>Parameters</h2>\n" << parameter_table(r);
  o << strprintf("<p>Edge residuals: RMS %.4g px, median |r| %.4g px, max %.4g px (%d edges). Marker residuals: RMS %.4g px, "
                 "median %.4g px, max %.4g px (%d coordinates). chi2/dof = %.4g.</p>\n",
                 r.edges.rms, r.edges.median_abs, r.edges.max_abs, r.edges.count, r.markers.rms, r.markers.median_abs,
                 r.markers.max_abs, r.markers.count, r.variance_factor);
  if (!r.noise.empty()) {
    o << "<table><tr><th>observations</th><th>residuals</th><th>stated &sigma;</th><th>estimated &sigma;</th><th>variance "
         "factor</th></tr>\n";
    for (const NoiseGroup& g : r.noise)
      o << "<tr><td>" << esc(g.name) << "</td><td>" << g.residuals << "</td><td>" << num(g.stated_sigma_px, 3) << " px</td><td>"
        << (g.estimated ? num(g.estimated_sigma_px, 3) + " px" : std::string("not estimated (too few)")) << "</td><td>"
        << num(g.variance_factor, 3) << "</td></tr>\n";
    o << "</table>\n<p>The uncertainties use the estimated noise of each group (variance components from the residuals).</p>\n";
  }
  if (r.distortion_selection) o << "<p>Distortion model selection: " << esc(r.distortion_selection->reason) << "</p>\n";

  o << "<h2>Correlation matrix</h2>\n" << correlation_svg(r.parameters);
  o << "<h2>Per-view residuals</h2>\n" << view_bars_svg(s.calibration);
  if (!s.calibration.rejected.empty()) {
    o << "<table><tr><th>rejected view</th><th>stage</th><th>reason</th></tr>\n";
    for (const auto& rv : s.calibration.rejected)
      o << "<tr><td>" << esc(rv.view_id) << "</td><td>" << esc(rv.stage) << "</td><td>" << esc(rv.reason) << "</td></tr>\n";
    o << "</table>\n";
  }
  o << "<h2>Residuals along the sensor</h2>\n" << residuals_along_v_svg(r, in.sensor_pixels);
  o << "<h2>Pose coverage</h2>\n" << coverage_svg(s.geometry);
  if (s.accuracy) o << "<h2>Accuracy on the view plane</h2>\n<p>" << esc(s.accuracy->summary) << "</p>\n";
  if (s.guidance) {
    o << "<h2>Guidance</h2>\n<p>" << esc(s.guidance->summary) << "</p>\n";
  }
  o << "<h2>Line profiles</h2>\n";
  for (const auto& p : poses) {
    const bool rejected = std::any_of(s.calibration.rejected.begin(), s.calibration.rejected.end(),
                                      [&](const RejectedView& rv) { return rv.view_id == p.id; });
    o << "<h3>" << esc(p.id) << (rejected ? " <span class='bad'>(rejected)</span>" : "") << "</h3>\n";
    if (!p.measurement_error.empty()) o << "<div class='warn'>Detection failed: " << esc(p.measurement_error) << "</div>\n";
    o << profile_svg(p);
  }
  for (const ReportMotion& m : motions) o << motion_section_html(m);
  o << "</body></html>\n";
  return o.str();
}

}  // namespace lscal
