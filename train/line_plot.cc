#include "train/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace prism {

Status WriteLinePlot(const std::string& path, const std::vector<LineSeries>& series, const LinePlotOptions& o) {
  auto tx = [&](double v) { return o.log_x ? std::log10(std::max(v, 1e-300)) : v; };
  auto ty = [&](double v) { return o.log_y ? std::log10(std::max(v, 1e-300)) : v; };
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i]) || (o.log_y && s.y[i] <= 0)) continue;
      x0 = std::min(x0, tx(s.x[i])), x1 = std::max(x1, tx(s.x[i]));
      y0 = std::min(y0, ty(s.y[i])), y1 = std::max(y1, ty(s.y[i]));
    }
  if (!std::isfinite(x0)) return InvalidArgument("plot '" + path + "': no finite points");
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) y1 = y0 + 1;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  cv::Mat img(o.height, o.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int l = 80, r = o.width - 200, t = 40, b = o.height - 60;
  auto px = [&](double v) { return static_cast<int>(l + (tx(v) - x0) / (x1 - x0) * (r - l)); };
  auto py = [&](double v) { return static_cast<int>(b - (ty(v) - y0) / (y1 - y0) * (b - t)); };
  cv::rectangle(img, {l, t}, {r, b}, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  char buf[64];
  for (int i = 0; i <= 4; ++i) {
    const double fy = y0 + (y1 - y0) * i / 4, fx = x0 + (x1 - x0) * i / 4;
    const int yy = static_cast<int>(b - (b - t) * i / 4.0), xx = static_cast<int>(l + (r - l) * i / 4.0);
    cv::line(img, {l, yy}, {r, yy}, cv::Scalar(225, 225, 225), 1, cv::LINE_AA);
    std::snprintf(buf, sizeof buf, "%.3g", o.log_y ? std::pow(10, fy) : fy);
    cv::putText(img, buf, {5, yy + 4}, font, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    std::snprintf(buf, sizeof buf, "%.3g", o.log_x ? std::pow(10, fx) : fx);
    cv::putText(img, buf, {xx - 15, b + 18}, font, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, o.title, {l, 25}, font, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, o.x_label, {(l + r) / 2 - 40, o.height - 20}, font, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, o.y_label, {5, t - 8}, font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  static const cv::Scalar kColors[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214},
                                       {189, 103, 148}, {75, 86, 140}, {194, 119, 227}, {127, 127, 127}};
  for (size_t k = 0; k < series.size(); ++k) {
    const cv::Scalar c = kColors[k % 8];
    const auto& s = series[k];
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && !(o.log_y && s.y[i] <= 0)) pts.emplace_back(px(s.x[i]), py(s.y[i]));
    if (pts.size() > 1) cv::polylines(img, pts, false, c, 2, cv::LINE_AA);
    for (const auto& p : pts) cv::circle(img, p, 3, c, cv::FILLED, cv::LINE_AA);
    const int ly = t + 20 + 22 * static_cast<int>(k);
    cv::line(img, {r + 15, ly - 4}, {r + 40, ly - 4}, c, 2, cv::LINE_AA);
    cv::putText(img, s.name, {r + 45, ly}, font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(path, img)) return NotFound("cannot write plot '" + path + "'");
  return Status::Ok();
}

}  // namespace prism
