#include "lscal/calib/model/pattern_print.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "lscal/calib/core/fixed_decimals.h"

namespace lscal {

Status PrintOptions::check() const {
  if (!(scale_bar_mm >= 10 && scale_bar_mm <= 500))
    return Error(ErrorCode::kInvalidArgument, "print options: scale_bar_mm must be in [10, 500]");
  return Status::ok();
}

namespace {

// The sheet as drawing primitives in millimetres from its top-left corner (y down).
struct Sheet {
  double width = 0, height = 0;
  std::vector<std::vector<std::pair<double, double>>> polygons;  // filled black
  struct Text { double x, y, size; std::string text; };
  std::vector<Text> texts;
  std::vector<std::array<double, 4>> lines;  // x0 y0 x1 y1, 0.3 mm black
};


Expected<Sheet> layout(const Pattern& p, const PrintOptions& o) {
  if (Status s = p.check(); !s) return s.error().with_context("pattern");
  if (Status s = o.check(); !s) return s.error();
  Sheet sh;
  sh.width = 1000 * p.sheet_width;
  sh.height = 1000 * p.sheet_height;
  auto mm = [&](double X, double Y) { return std::make_pair(1000 * (X + p.sheet_origin.x()), 1000 * (Y + p.sheet_origin.y())); };
  const double w = p.triangle_width, h = p.triangle_height, s = p.marker_size;
  for (int k = 0; k < p.num_triangles; ++k) sh.polygons.push_back({mm(0, k * h), mm(w, k * h), mm(0, (k + 1) * h)});
  for (const auto& m : p.markers) {
    const double x = m.centre.x(), y = m.centre.y();
    sh.polygons.push_back({mm(x, y), mm(x + s, y), mm(x + s, y + s), mm(x, y + s)});
    sh.polygons.push_back({mm(x - s, y - s), mm(x, y - s), mm(x, y), mm(x - s, y)});
  }
  double top = 1e9, bottom = -1e9, left = 1e9, right = -1e9;
  for (const auto& poly : sh.polygons)
    for (const auto& [x, y] : poly) top = std::min(top, y), bottom = std::max(bottom, y), left = std::min(left, x), right = std::max(right, x);
  if (left < 0 || top < 0 || right > sh.width || bottom > sh.height)
    return Error(ErrorCode::kInvalidArgument, "pattern '" + p.name + "' does not fit on its " + fixed_decimals(sh.width, 0) + " x " +
                                                  fixed_decimals(sh.height, 0) + " mm sheet (it spans x " + fixed_decimals(left, 1) + ".." + fixed_decimals(right, 1) +
                                                  " mm, y " + fixed_decimals(top, 1) + ".." + fixed_decimals(bottom, 1) +
                                                  " mm): change sheet.origin or the sheet size");
  if (!o.annotate) return sh;
  // Annotations in the widest free band above or below the pattern, away from the view plane's
  // crossing of the triangles (text there would add edges to the line-scan profile).
  const double band_top = top, band_bottom = sh.height - bottom;
  const bool below = band_bottom >= band_top;
  const double band = below ? band_bottom : band_top;
  if (band < 14 || o.scale_bar_mm + 20 > sh.width)
    return Error(ErrorCode::kInvalidArgument, "pattern '" + p.name + "': no room on the sheet for the scale bar and the "
                                              "dimensions (needs a 14 mm band above or below); use annotate = false or a larger sheet");
  const double y0 = below ? bottom + 0.5 * band - 4 : 0.5 * band - 4;  // scale bar top
  const double x0 = 10;
  sh.polygons.push_back({{x0, y0}, {x0 + o.scale_bar_mm, y0}, {x0 + o.scale_bar_mm, y0 + 1.5}, {x0, y0 + 1.5}});
  for (int i = 0; i <= static_cast<int>(o.scale_bar_mm / 10); ++i)
    sh.lines.push_back({x0 + 10 * i, y0 - (i % 5 == 0 ? 3.0 : 1.5), x0 + 10 * i, y0});
  sh.texts.push_back({x0, y0 + 5.5, 3.2, "0"});
  sh.texts.push_back({x0 + o.scale_bar_mm - 6, y0 + 5.5, 3.2, fixed_decimals(o.scale_bar_mm, 0) + " mm"});
  const double tx = x0 + o.scale_bar_mm + 8;
  sh.texts.push_back({tx, y0 - 1, 3.2, "lscal pattern '" + p.name + "': " + std::to_string(p.num_triangles) + " triangles w = " +
                                          fixed_decimals(1000 * w, 1) + " mm, h = " + fixed_decimals(1000 * h, 1) + " mm; X-corner squares " +
                                          fixed_decimals(1000 * s, 1) + " mm"});
  sh.texts.push_back({tx, y0 + 4, 3.2, "Print at 100% (no fit-to-page). The bar must measure " + fixed_decimals(o.scale_bar_mm, 0) +
                                         " mm, the triangles' bases " + fixed_decimals(1000 * w, 1) + " mm."});
  return sh;
}

std::string escape_xml(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '\'') out += "&apos;";
    else out += c;
  }
  return out;
}

std::string escape_pdf(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '(' || c == ')' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

Expected<std::string> pattern_svg(const Pattern& p, const PrintOptions& o) {
  auto sh = layout(p, o);
  if (!sh) return sh.error();
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fixed_decimals(sh->width, 3) << "mm\" height=\"" << fixed_decimals(sh->height, 3)
    << "mm\" viewBox=\"0 0 " << fixed_decimals(sh->width, 3) << " " << fixed_decimals(sh->height, 3) << "\">\n"
    << "<title>" << escape_xml(p.name) << "</title>\n"
    << "<rect x=\"0\" y=\"0\" width=\"" << fixed_decimals(sh->width, 3) << "\" height=\"" << fixed_decimals(sh->height, 3) << "\" fill=\"white\"/>\n";
  for (const auto& poly : sh->polygons) {
    s << "<polygon fill=\"black\" points=\"";
    for (size_t i = 0; i < poly.size(); ++i) s << (i ? " " : "") << fixed_decimals(poly[i].first, 3) << "," << fixed_decimals(poly[i].second, 3);
    s << "\"/>\n";
  }
  for (const auto& l : sh->lines)
    s << "<line x1=\"" << fixed_decimals(l[0], 3) << "\" y1=\"" << fixed_decimals(l[1], 3) << "\" x2=\"" << fixed_decimals(l[2], 3) << "\" y2=\"" << fixed_decimals(l[3], 3)
      << "\" stroke=\"black\" stroke-width=\"0.3\"/>\n";
  for (const auto& t : sh->texts)
    s << "<text x=\"" << fixed_decimals(t.x, 3) << "\" y=\"" << fixed_decimals(t.y, 3) << "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\""
      << fixed_decimals(t.size, 3) << "\">" << escape_xml(t.text) << "</text>\n";
  s << "</svg>\n";
  return s.str();
}

Expected<std::string> pattern_pdf(const Pattern& p, const PrintOptions& o) {
  auto sh = layout(p, o);
  if (!sh) return sh.error();
  const double k = 72.0 / 25.4;  // points per millimetre
  auto X = [&](double x) { return fixed_decimals(k * x, 3); };
  auto Y = [&](double y) { return fixed_decimals(k * (sh->height - y), 3); };  // PDF's y points up
  std::ostringstream c;
  c << "0 g\n";
  for (const auto& poly : sh->polygons) {
    for (size_t i = 0; i < poly.size(); ++i) c << X(poly[i].first) << " " << Y(poly[i].second) << (i ? " l\n" : " m\n");
    c << "h f\n";
  }
  c << "0 G " << fixed_decimals(0.3 * k, 3) << " w\n";
  for (const auto& l : sh->lines) c << X(l[0]) << " " << Y(l[1]) << " m " << X(l[2]) << " " << Y(l[3]) << " l S\n";
  for (const auto& t : sh->texts)
    c << "BT /F1 " << fixed_decimals(t.size * k * 1.4, 2) << " Tf " << X(t.x) << " " << Y(t.y) << " Td (" << escape_pdf(t.text) << ") Tj ET\n";
  const std::string content = c.str();

  std::vector<std::string> objects = {
      "<< /Type /Catalog /Pages 2 0 R >>",
      "<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
      "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " + fixed_decimals(k * sh->width, 3) + " " + fixed_decimals(k * sh->height, 3) +
          "] /Contents 4 0 R /Resources << /Font << /F1 5 0 R >> >> >>",
      "<< /Length " + std::to_string(content.size()) + " >>\nstream\n" + content + "endstream",
      "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica >>",
  };
  std::string pdf = "%PDF-1.4\n%\xE2\xE3\xCF\xD3\n";
  std::vector<size_t> offsets;
  for (size_t i = 0; i < objects.size(); ++i) {
    offsets.push_back(pdf.size());
    pdf += std::to_string(i + 1) + " 0 obj\n" + objects[i] + "\nendobj\n";
  }
  const size_t xref = pdf.size();
  pdf += "xref\n0 " + std::to_string(objects.size() + 1) + "\n0000000000 65535 f \n";
  for (size_t off : offsets) {
    char b[32];
    std::snprintf(b, sizeof b, "%010zu 00000 n \n", off);
    pdf += b;
  }
  pdf += "trailer\n<< /Size " + std::to_string(objects.size() + 1) + " /Root 1 0 R >>\nstartxref\n" + std::to_string(xref) +
         "\n%%EOF\n";
  return pdf;
}

}  // namespace lscal
