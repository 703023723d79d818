// A small line chart written to PNG with OpenCV: training curves, sweep plots.
#pragma once

#include <string>
#include <vector>

#include "common/util/status.h"

namespace prism {

struct LineSeries {
  std::string name;
  std::vector<double> x, y;
};

struct LinePlotOptions {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  int width = 900, height = 560;
};

Status WriteLinePlot(const std::string& path, const std::vector<LineSeries>& series, const LinePlotOptions& options);

}  // namespace prism
