// PushT's physics: a Box2D world built from the state (walls, the T block with the reference's mass
// properties, the kinematic disc agent). PushTTask builds a fresh World for every env step from its state
// vector, so no solver state survives between steps (pusht_task.h).
#pragma once

#include <box2d/box2d.h>

#include "common/tasks/pusht/pusht_geometry.h"

namespace prism::pusht {

// Box2D's solver iterations per substep.
constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;

inline float ToMetres(double px) { return static_cast<float>(px / kPixelsPerMetre); }

// A fresh world holding the walls, the block at `pose` and the agent at (ax, ay); `friction` on the block's
// and the agent's fixtures (the walls are frictionless).
struct World {
  b2World world{b2Vec2(0.0f, 0.0f)};
  b2Body* block = nullptr;
  b2Body* agent = nullptr;
  World(const BlockPose& pose, double ax, double ay, double friction);
};

}  // namespace prism::pusht
