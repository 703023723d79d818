// PushT's geometry and constants: the world, the T block, the goal pose, the success test and
// distances, in the reference's pixel units with y down (conventions in pusht_task.h). Pure functions,
// no physics and no drawing: pusht_physics.h builds Box2D worlds from these numbers, the renderer
// (pusht_renderer.cc) draws them, the expert (pusht_expert.h) plans over them.
#pragma once

#include <array>
#include <numbers>

#include "common/tasks/task.h"

namespace prism {
namespace pusht {

// Layout of the state vector (also ObservationState, as floats).
enum StateIndex : int {
  kAgentX = 0,
  kAgentY,
  kBlockX,
  kBlockY,
  kBlockAngle,
  kAgentVx,
  kAgentVy,
  kStateSize,
};

constexpr double kWorldSize = 512.0;   // pixels
constexpr double kWallLow = 5.0;       // wall centre lines (2 px radius segments)
constexpr double kWallHigh = 506.0;
constexpr double kWallRadius = 2.0;
constexpr double kAgentRadius = 15.0;
constexpr double kActionScale = 100.0;  // target = agent position + 100 * action
constexpr double kKp = 100.0, kKv = 20.0;
constexpr double kDt = 0.01;            // physics substep, seconds
constexpr int kSubsteps = 10;           // per env step (10 Hz control)
constexpr double kPixelsPerMetre = 100.0;  // Box2D scale: the bar is 1.2 m x 0.3 m

// The T in body coordinates (pixels); see the header comment.
constexpr double kBarHalfWidth = 60.0, kBarHeight = 30.0;
constexpr double kStemHalfWidth = 15.0, kStemBottom = 120.0;
constexpr double kCogY = 45.0;                  // (0, 15) and (0, 75) averaged
constexpr double kBlockMass = 1.0;
constexpr double kBlockInertia = 3000.0;        // about the centre of gravity, px^2 (the reference's value)
// Agent-block contact friction. The reference writes `body.friction = 1` on pymunk
// *Bodies*, which have no friction (friction is a pymunk *Shape* property, default
// 0), so the reference's contacts are frictionless: the default is 0. Datasets
// collected before 2026-12-15 (the "-v1" sets) used 1 (task option "friction").
// Walls have none in either (the reference sets none).
constexpr double kFriction = 0.0;
constexpr double kFrictionV1 = 1.0;

// The fixed goal pose of the expert and of the debug overlay.
struct BlockPose {
  double x = 0, y = 0, angle = 0;
};
constexpr BlockPose kGoalPose{256.0, 256.0, std::numbers::pi / 4};

// Thresholds of the success test.
constexpr double kSuccessDistance = 20.0;              // pixels
constexpr double kSuccessAngle = std::numbers::pi / 9;  // radians
// Distance(): pixel norm + kAngleWeight * |angle difference| (100 px per radian,
// so the angle threshold pi/9 weighs about as much as 35 px).
constexpr double kAngleWeight = 100.0;

// Wraps an angle to [-pi, pi).
double WrapAngle(double angle);

// The block-pose-only test the expert uses: block position within 20 px and
// angle within pi/9 of `goal` (default: the fixed goal pose). The agent is ignored.
bool BlockPoseReached(const TaskState& state, const BlockPose& goal = kGoalPose);

// The T's outline (8 vertices, world pixels) for a block pose, clockwise on screen
// starting at the bar's top-left corner.
std::array<std::array<double, 2>, 8> BlockOutline(const BlockPose& pose);

// Distance (pixels) from a world point to the T at `pose` (0 inside).
double DistanceToBlock(const BlockPose& pose, double x, double y);

}  // namespace pusht

}  // namespace prism
