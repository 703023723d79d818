// PushTTask::Render and RenderDebug: the scene drawn with OpenCV at the output size.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/tasks/pusht/pusht_task.h"

namespace prism {

using namespace pusht;

namespace {

// The reference's colours (pygame names), as RGB.
const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kWallColour(211, 211, 211);     // LightGray
const cv::Scalar kBlockColour(119, 136, 153);    // LightSlateGray
const cv::Scalar kAgentColour(65, 105, 225);     // RoyalBlue
const cv::Scalar kGoalFill(144, 238, 144);       // LightGreen
const cv::Scalar kGoalEdge(34, 139, 34);         // ForestGreen

// Sub-pixel drawing: OpenCV takes fixed-point coordinates with this many fraction bits.
constexpr int kShift = 4;
constexpr double kFixed = 1 << kShift;

}  // namespace

Status PushTTask::Draw(int size, const BlockPose* goal, Image* out) const {
  if (size < 8 || size > 4096) return InvalidArgument("pusht render size must be in [8, 4096], got " + std::to_string(size));
  if (out == nullptr) return InvalidArgument("pusht render needs an output image");
  out->height = out->width = size;
  out->rgb.resize(static_cast<size_t>(size) * size * 3);
  // The Mat is a view of the Image's buffer; channel order is whatever we write: RGB.
  cv::Mat canvas(size, size, CV_8UC3, out->rgb.data());
  canvas.setTo(kBackground);

  const double scale = size / kWorldSize;
  // World x maps to image column x * scale - 0.5 (OpenCV puts pixel centres on integers).
  auto to_image = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x * scale - 0.5) * kFixed)),
                     static_cast<int>(std::lround((y * scale - 0.5) * kFixed)));
  };
  auto fill = [&](const std::vector<cv::Point>& pts, const cv::Scalar& colour) {
    const cv::Point* p = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::fillPoly(canvas, &p, &n, 1, colour, cv::LINE_AA, kShift);
  };
  auto outline_points = [&](const BlockPose& pose) {
    std::vector<cv::Point> pts;
    for (const auto& v : BlockOutline(pose)) pts.push_back(to_image(v[0], v[1]));
    return pts;
  };

  // Walls: the reference's 2 px radius segments, drawn as 4 px bands.
  constexpr double lo = kWallLow - kWallRadius, hi = kWallHigh + kWallRadius;
  const double bands[4][4] = {{lo, lo, hi, kWallLow + kWallRadius},
                              {lo, kWallHigh - kWallRadius, hi, hi},
                              {lo, lo, kWallLow + kWallRadius, hi},
                              {kWallHigh - kWallRadius, lo, hi, hi}};
  for (const auto& b : bands)
    fill({to_image(b[0], b[1]), to_image(b[2], b[1]), to_image(b[2], b[3]), to_image(b[0], b[3])}, kWallColour);

  if (goal != nullptr) {
    const std::vector<cv::Point> pts = outline_points(*goal);
    fill(pts, kGoalFill);
    const cv::Point* p = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::polylines(canvas, &p, &n, 1, true, kGoalEdge, std::max(1, static_cast<int>(std::lround(2 * scale))), cv::LINE_AA,
                  kShift);
  }
  fill(outline_points(block_pose()), kBlockColour);
  cv::circle(canvas, to_image(state_[kAgentX], state_[kAgentY]),
             static_cast<int>(std::lround(kAgentRadius * scale * kFixed)), kAgentColour, cv::FILLED, cv::LINE_AA, kShift);
  return Status::Ok();
}

}  // namespace prism
