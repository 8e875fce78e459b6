#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace lscal::cli {

namespace {

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

}  // namespace

std::string svg_plot(const std::string& title, const std::vector<PlotPanel>& panels) {
  const double pw = 440, ph = 320, ml = 70, mr = 20, mt = 50, mb = 50;
  const double W = panels.size() * (pw + ml + mr);
  size_t num_series = 0;
  for (const auto& p : panels) num_series = std::max(num_series, p.series.size());
  const double legend_h = 22.0 * ((num_series + 2) / 3);
  const double H = mt + ph + mb + legend_h + 10;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' viewBox='0 0 " << W << " "
    << H << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << W / 2 << "' y='20' text-anchor='middle' font-size='15'>" << escape(title) << "</text>\n";
  for (size_t pi = 0; pi < panels.size(); ++pi) {
    const PlotPanel& p = panels[pi];
    const double x0 = pi * (pw + ml + mr) + ml, y0 = mt;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    for (const auto& se : p.series)
      for (size_t i = 0; i < se.x.size(); ++i) {
        if (!std::isfinite(se.y[i]) || (p.log_y && se.y[i] <= 0)) continue;
        xmin = std::min(xmin, se.x[i]);
        xmax = std::max(xmax, se.x[i]);
        ymin = std::min(ymin, se.y[i]);
        ymax = std::max(ymax, se.y[i]);
      }
    if (!std::isfinite(xmin)) continue;
    if (xmax == xmin) xmax = xmin + 1;
    if (p.log_y) {
      ymin = std::pow(10, std::floor(std::log10(ymin)));
      ymax = std::pow(10, std::ceil(std::log10(ymax)));
    } else {
      ymin = std::min(0.0, ymin);
      ymax = ymax * 1.1 + 1e-12;
    }
    auto X = [&](double x) { return x0 + (x - xmin) / (xmax - xmin) * pw; };
    auto Y = [&](double y) {
      const double t = p.log_y ? (std::log10(y) - std::log10(ymin)) / (std::log10(ymax) - std::log10(ymin))
                               : (y - ymin) / (ymax - ymin);
      return y0 + ph - t * ph;
    };
    s << "<rect x='" << x0 << "' y='" << y0 << "' width='" << pw << "' height='" << ph
      << "' fill='none' stroke='#444'/>\n";
    s << "<text x='" << x0 + pw / 2 << "' y='" << y0 - 8 << "' text-anchor='middle'>" << escape(p.title) << "</text>\n";
    s << "<text x='" << x0 + pw / 2 << "' y='" << y0 + ph + 38 << "' text-anchor='middle'>" << escape(p.xlabel)
      << "</text>\n";
    s << "<text transform='translate(" << x0 - 52 << "," << y0 + ph / 2 << ") rotate(-90)' text-anchor='middle'>"
      << escape(p.ylabel) << "</text>\n";
    // Ticks.
    for (int i = 0; i <= 5; ++i) {
      const double xv = xmin + (xmax - xmin) * i / 5.0;
      s << "<line x1='" << X(xv) << "' y1='" << y0 + ph << "' x2='" << X(xv) << "' y2='" << y0 + ph + 5
        << "' stroke='#444'/><text x='" << X(xv) << "' y='" << y0 + ph + 18 << "' text-anchor='middle'>" << fmt(xv)
        << "</text>\n";
    }
    if (p.log_y) {
      for (double d = ymin; d <= ymax * 1.0001; d *= 10) {
        s << "<line x1='" << x0 << "' y1='" << Y(d) << "' x2='" << x0 + pw << "' y2='" << Y(d)
          << "' stroke='#ddd'/><text x='" << x0 - 6 << "' y='" << Y(d) + 4 << "' text-anchor='end'>" << fmt(d)
          << "</text>\n";
      }
    } else {
      for (int i = 0; i <= 5; ++i) {
        const double d = ymin + (ymax - ymin) * i / 5.0;
        s << "<line x1='" << x0 << "' y1='" << Y(d) << "' x2='" << x0 + pw << "' y2='" << Y(d)
          << "' stroke='#ddd'/><text x='" << x0 - 6 << "' y='" << Y(d) + 4 << "' text-anchor='end'>" << fmt(d)
          << "</text>\n";
      }
    }
    for (size_t si = 0; si < p.series.size(); ++si) {
      const PlotSeries& se = p.series[si];
      const char* c = kColours[si % 8];
      s << "<polyline fill='none' stroke='" << c << "' stroke-width='1.8'" << (se.dashed ? " stroke-dasharray='6,4'" : "")
        << " points='";
      for (size_t i = 0; i < se.x.size(); ++i)
        if (std::isfinite(se.y[i]) && (!p.log_y || se.y[i] > 0)) s << X(se.x[i]) << "," << Y(se.y[i]) << " ";
      s << "'/>\n";
      for (size_t i = 0; i < se.x.size(); ++i)
        if (!se.dashed && std::isfinite(se.y[i]) && (!p.log_y || se.y[i] > 0))
          s << "<circle cx='" << X(se.x[i]) << "' cy='" << Y(se.y[i]) << "' r='2.5' fill='" << c << "'/>\n";
    }
  }
  if (!panels.empty()) {
    const auto& series = panels.front().series;
    for (size_t si = 0; si < series.size(); ++si) {
      const double lx = ml + (si % 3) * 260.0, ly = mt + ph + mb + 12 + 22.0 * (si / 3);
      s << "<line x1='" << lx << "' y1='" << ly << "' x2='" << lx + 30 << "' y2='" << ly << "' stroke='"
        << kColours[si % 8] << "' stroke-width='2'" << (series[si].dashed ? " stroke-dasharray='6,4'" : "")
        << "/><text x='" << lx + 36 << "' y='" << ly + 4 << "'>" << escape(series[si].name) << "</text>\n";
    }
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace lscal::cli
