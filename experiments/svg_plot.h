// Small static SVG line plots for the reports (success rate against K or against s), readable on
// GitHub and in any browser: lines with +-1 std error bars, optional log x axis, dashed horizontal
// reference lines, a legend. Text only; no plotting library in the dependency list.
#pragma once

#include <string>
#include <vector>

namespace prism::experiments {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y, err;  // err: +-1 std per point (may be empty)
};

struct ReferenceLine {
  std::string name;
  double y = 0;
};

struct PlotSpec {
  std::string title, x_label, y_label = "success rate";
  bool log_x = false;
  double y_min = 0, y_max = 1;
  std::vector<PlotSeries> series;
  std::vector<ReferenceLine> references;
};

std::string RenderSvg(const PlotSpec& spec);

}  // namespace prism::experiments
