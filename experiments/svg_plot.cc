#include "experiments/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace prism::experiments {

namespace {

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string Tick(double v) {
  char b[32];
  const double e = std::log10(std::fabs(v));
  if (std::fabs(v) >= 1000 && std::fabs(e - std::round(e)) < 1e-9) std::snprintf(b, sizeof b, "1e%d", static_cast<int>(std::lround(e)));
  else std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

std::string RenderSvg(const PlotSpec& p) {
  const double W = 560, H = 340, L = 60, R = 150, T = 30, B = 50;
  std::set<double> xs;
  for (const auto& s : p.series) xs.insert(s.x.begin(), s.x.end());
  auto fx = [&](double x) { return p.log_x ? std::log10(x) : x; };
  double x0 = xs.empty() ? 0 : fx(*xs.begin()), x1 = xs.empty() ? 1 : fx(*xs.rbegin());
  if (x1 - x0 < 1e-12) { x0 -= 1; x1 += 1; }
  const double pad = 0.05 * (x1 - x0);
  x0 -= pad;
  x1 += pad;
  auto px = [&](double x) { return L + (fx(x) - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double y) {
    y = std::clamp(y, p.y_min, p.y_max);
    return H - B - (y - p.y_min) / (p.y_max - p.y_min) * (H - T - B);
  };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
  o << "<text x=\"" << L << "\" y=\"18\" font-size=\"13\">" << Escape(p.title) << "</text>\n";
  for (int i = 0; i <= 4; ++i) {
    const double v = p.y_min + (p.y_max - p.y_min) * i / 4.0;
    o << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << Num(py(v)) << "\" y2=\"" << Num(py(v))
      << "\" stroke=\"#eee\"/>\n<text x=\"" << L - 6 << "\" y=\"" << Num(py(v) + 4) << "\" font-size=\"10\" text-anchor=\"end\">"
      << Tick(v) << "</text>\n";
  }
  o << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << H - B << "\" y2=\"" << H - B << "\" stroke=\"#555\"/>\n";
  o << "<line x1=\"" << L << "\" x2=\"" << L << "\" y1=\"" << T << "\" y2=\"" << H - B << "\" stroke=\"#555\"/>\n";
  for (double x : xs)
    o << "<text x=\"" << Num(px(x)) << "\" y=\"" << H - B + 15 << "\" font-size=\"10\" text-anchor=\"middle\">" << Tick(x) << "</text>\n";
  o << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 12 << "\" font-size=\"11\" text-anchor=\"middle\">" << Escape(p.x_label)
    << (p.log_x ? " (log scale)" : "") << "</text>\n";
  o << "<text transform=\"translate(16," << (T + H - B) / 2 << ") rotate(-90)\" font-size=\"11\" text-anchor=\"middle\">"
    << Escape(p.y_label) << "</text>\n";
  int legend = 0;
  auto legend_entry = [&](const std::string& name, const char* color, bool dashed) {
    const double y = T + 8 + 16 * legend++;
    o << "<line x1=\"" << W - R + 10 << "\" x2=\"" << W - R + 30 << "\" y1=\"" << y << "\" y2=\"" << y << "\" stroke=\"" << color
      << "\" stroke-width=\"2\"" << (dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n<text x=\"" << W - R + 35 << "\" y=\""
      << y + 4 << "\" font-size=\"11\">" << Escape(name) << "</text>\n";
  };
  size_t ci = 0;
  for (const auto& s : p.series) {
    const char* c = kColors[ci++ % 8];
    o << "<polyline fill=\"none\" stroke=\"" << c << "\" stroke-width=\"2\" points=\"";
    for (size_t i = 0; i < s.x.size(); ++i) o << Num(px(s.x[i])) << "," << Num(py(s.y[i])) << " ";
    o << "\"/>\n";
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (i < s.err.size() && s.err[i] > 0)
        o << "<line x1=\"" << Num(px(s.x[i])) << "\" x2=\"" << Num(px(s.x[i])) << "\" y1=\"" << Num(py(s.y[i] - s.err[i]))
          << "\" y2=\"" << Num(py(s.y[i] + s.err[i])) << "\" stroke=\"" << c << "\"/>\n";
      o << "<circle cx=\"" << Num(px(s.x[i])) << "\" cy=\"" << Num(py(s.y[i])) << "\" r=\"3\" fill=\"" << c << "\"/>\n";
    }
    legend_entry(s.name, c, false);
  }
  for (const auto& r : p.references) {
    const char* c = kColors[ci++ % 8];
    o << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << Num(py(r.y)) << "\" y2=\"" << Num(py(r.y)) << "\" stroke=\"" << c
      << "\" stroke-width=\"1.5\" stroke-dasharray=\"5,3\"/>\n";
    legend_entry(r.name, c, true);
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace prism::experiments
