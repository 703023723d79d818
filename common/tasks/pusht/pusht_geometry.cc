#include "common/tasks/pusht/pusht_geometry.h"

#include <algorithm>
#include <cmath>

namespace prism {
namespace pusht {
namespace {

constexpr double kPi = std::numbers::pi;

// The T's outline in body coordinates, clockwise on screen (y down).
constexpr std::array<std::array<double, 2>, 8> kLocalOutline = {{
    {-kBarHalfWidth, 0.0},
    {kBarHalfWidth, 0.0},
    {kBarHalfWidth, kBarHeight},
    {kStemHalfWidth, kBarHeight},
    {kStemHalfWidth, kStemBottom},
    {-kStemHalfWidth, kStemBottom},
    {-kStemHalfWidth, kBarHeight},
    {-kBarHalfWidth, kBarHeight},
}};

// Distance from (x, y) to the axis-aligned box [x0, x1] x [y0, y1] (0 inside).
double BoxDistance(double x, double y, double x0, double x1, double y0, double y1) {
  const double dx = std::max({x0 - x, 0.0, x - x1});
  const double dy = std::max({y0 - y, 0.0, y - y1});
  return std::hypot(dx, dy);
}

}  // namespace

double WrapAngle(double angle) {
  double r = angle - 2 * kPi * std::floor((angle + kPi) / (2 * kPi));
  // floor() of a rounded quotient can leave r a hair outside the interval.
  if (r >= kPi) r -= 2 * kPi;
  if (r < -kPi) r += 2 * kPi;
  return r;
}

bool BlockPoseReached(const TaskState& state, const BlockPose& goal) {
  if (state.size() < kStateSize) return false;
  const double d = std::hypot(state[kBlockX] - goal.x, state[kBlockY] - goal.y);
  return d < kSuccessDistance && std::abs(WrapAngle(state[kBlockAngle] - goal.angle)) < kSuccessAngle;
}

std::array<std::array<double, 2>, 8> BlockOutline(const BlockPose& pose) {
  const double c = std::cos(pose.angle), s = std::sin(pose.angle);
  std::array<std::array<double, 2>, 8> out;
  for (size_t i = 0; i < out.size(); ++i) {
    const auto& v = kLocalOutline[i];
    out[i] = {pose.x + c * v[0] - s * v[1], pose.y + s * v[0] + c * v[1]};
  }
  return out;
}

double DistanceToBlock(const BlockPose& pose, double x, double y) {
  const double c = std::cos(pose.angle), s = std::sin(pose.angle);
  const double dx = x - pose.x, dy = y - pose.y;
  const double lx = c * dx + s * dy, ly = -s * dx + c * dy;  // into body coordinates
  return std::min(BoxDistance(lx, ly, -kBarHalfWidth, kBarHalfWidth, 0.0, kBarHeight),
                  BoxDistance(lx, ly, -kStemHalfWidth, kStemHalfWidth, kBarHeight, kStemBottom));
}

}  // namespace pusht

}  // namespace prism
