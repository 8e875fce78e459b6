// Minimal SVG line plots (log or linear y) for experiment figures: no dependencies, one file.
#pragma once

#include <string>
#include <vector>

namespace lscal::cli {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
  bool dashed = false;
};

struct PlotPanel {
  std::string title, xlabel, ylabel;
  bool log_y = true;
  std::vector<PlotSeries> series;
};

// Panels side by side, with a shared legend beneath.
std::string svg_plot(const std::string& title, const std::vector<PlotPanel>& panels);

}  // namespace lscal::cli
