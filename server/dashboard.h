// The HTML dashboard served at GET /: one self-contained page (no external
// CDN or files) whose inline script reads GET /v1/dashboard and draws the sweep
// list, each sweep's results table, and inline-SVG plots of success rate
// against K (one line per method) and against s (methods with a prior).
#pragma once

#include <string>

namespace prism::server {

const std::string& DashboardHtml();

}  // namespace prism::server
