#include "common/tasks/pusht/pusht_physics.h"

namespace prism::pusht {
namespace {

// Box2D's polygons carry a skin of b2_polygonRadius around their vertices; the
// T's and walls' boxes are shrunk by it so that the collision surface is the
// reference geometry (with corners rounded by 1 px).
constexpr double kSkinPx = b2_polygonRadius * kPixelsPerMetre;
constexpr double kWallDepth = 50.0;  // px, collision boxes behind the walls' inner faces

}  // namespace

World::World(const BlockPose& pose, double ax, double ay, double friction) {
  world.SetAllowSleeping(false);
  // Continuous collision (Box2D's default) stays on: when the unstoppable
  // kinematic agent squeezes the block against a wall, time-of-impact
  // sub-stepping keeps the block out of the wall.

  b2BodyDef wall_def;  // static
  b2Body* walls = world.CreateBody(&wall_def);
  // The reference's walls are capsules of radius 2 along x, y = 5 and 506, so
  // their inner faces are at 7 and 504. Only those faces matter; the boxes
  // extend kWallDepth outwards so that nothing can tunnel through them.
  constexpr double inner_lo = kWallLow + kWallRadius, inner_hi = kWallHigh - kWallRadius;
  constexpr double half_depth = 0.5 * kWallDepth - kSkinPx;
  constexpr double half_len = 0.5 * kWorldSize + kWallDepth;
  constexpr double mid = 0.5 * kWorldSize;
  const double centres[4][2] = {{mid, inner_lo - 0.5 * kWallDepth},
                                {mid, inner_hi + 0.5 * kWallDepth},
                                {inner_lo - 0.5 * kWallDepth, mid},
                                {inner_hi + 0.5 * kWallDepth, mid}};
  for (int i = 0; i < 4; ++i) {
    const bool horizontal = i < 2;
    b2PolygonShape box;
    box.SetAsBox(ToMetres(horizontal ? half_len : half_depth), ToMetres(horizontal ? half_depth : half_len),
                 b2Vec2(ToMetres(centres[i][0]), ToMetres(centres[i][1])), 0.0f);
    b2FixtureDef fd;
    fd.shape = &box;
    fd.friction = 0.0f;
    walls->CreateFixture(&fd);
  }

  b2BodyDef block_def;
  block_def.type = b2_dynamicBody;
  block_def.position.Set(ToMetres(pose.x), ToMetres(pose.y));
  block_def.angle = static_cast<float>(pose.angle);
  block = world.CreateBody(&block_def);
  const double half_bar = 0.5 * kBarHeight, half_stem = 0.5 * (kStemBottom - kBarHeight);
  b2PolygonShape bar, stem;
  bar.SetAsBox(ToMetres(kBarHalfWidth - kSkinPx), ToMetres(half_bar - kSkinPx), b2Vec2(0.0f, ToMetres(half_bar)), 0.0f);
  stem.SetAsBox(ToMetres(kStemHalfWidth - kSkinPx), ToMetres(half_stem - kSkinPx),
                b2Vec2(0.0f, ToMetres(kBarHeight + half_stem)), 0.0f);
  for (const b2PolygonShape* shape : {&bar, &stem}) {
    b2FixtureDef fd;
    fd.shape = shape;
    fd.density = 1.0f;  // replaced by SetMassData below
    fd.friction = static_cast<float>(friction);
    block->CreateFixture(&fd);
  }
  // The reference's mass properties, not Box2D's area-weighted ones: mass 1,
  // centre of gravity (0, 45), inertia 3000 px^2 about it. b2MassData::I is
  // about the body origin, hence the parallel-axis term.
  const double s2 = kPixelsPerMetre * kPixelsPerMetre;
  b2MassData mass;
  mass.mass = static_cast<float>(kBlockMass);
  mass.center.Set(0.0f, ToMetres(kCogY));
  mass.I = static_cast<float>((kBlockInertia + kBlockMass * kCogY * kCogY) / s2);
  block->SetMassData(&mass);

  b2BodyDef agent_def;
  agent_def.type = b2_kinematicBody;  // moved by the PD rule, never by contacts
  agent_def.position.Set(ToMetres(ax), ToMetres(ay));
  agent = world.CreateBody(&agent_def);
  b2CircleShape disc;
  disc.m_radius = ToMetres(kAgentRadius);
  b2FixtureDef fd;
  fd.shape = &disc;
  fd.friction = static_cast<float>(friction);
  agent->CreateFixture(&fd);
}

}  // namespace prism::pusht
