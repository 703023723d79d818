#include "common/tasks/pusht/pusht_task.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/tasks/task_factories.h"
#include "common/util/random.h"

namespace prism {
namespace pusht {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr uint64_t kResetStream = 0x5075736854526573ull;  // "PushTRes": the reset's key namespace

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

using namespace pusht;

namespace {

// Box2D's polygons carry a skin of b2_polygonRadius around their vertices; the
// T's and walls' boxes are shrunk by it so that the collision surface is the
// reference geometry (with corners rounded by 1 px).
constexpr double kSkinPx = b2_polygonRadius * kPixelsPerMetre;
constexpr double kWallDepth = 50.0;  // px, collision boxes behind the walls' inner faces

inline float ToMetres(double px) { return static_cast<float>(px / kPixelsPerMetre); }

// A fresh world holding the walls, the block at `pose` and the agent at (ax, ay).
struct World {
  b2World world{b2Vec2(0.0f, 0.0f)};
  b2Body* block = nullptr;
  b2Body* agent = nullptr;

  World(const BlockPose& pose, double ax, double ay, double friction) {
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
};

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;

// True when the block's outline keeps 1 px from the walls' inner faces (7 and 504).
bool ClearOfWalls(const BlockPose& pose) {
  constexpr double lo = kWallLow + kWallRadius + 1.0, hi = kWallHigh - kWallRadius - 1.0;
  for (const auto& v : BlockOutline(pose))
    if (v[0] < lo || v[0] > hi || v[1] < lo || v[1] > hi) return false;
  return true;
}

}  // namespace

struct PushTTask::Physics {
  std::optional<World> world;
};

void PushTTask::PhysicsDeleter::operator()(Physics* p) const { delete p; }

StatusOr<PushTOptions> PushTOptions::FromJson(const nlohmann::json& j) {
  PushTOptions o;
  if (!j.is_object()) return InvalidArgument("pusht task options must be a JSON object, got " + j.dump());
  for (const auto& [key, value] : j.items()) {
    if (key == "friction") {
      if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < 0)
        return InvalidArgument("pusht task option 'friction' must be a finite number >= 0, got " + value.dump());
      o.friction = value.get<double>();
    } else if (key == "clip_actions") {
      if (!value.is_boolean()) return InvalidArgument("pusht task option 'clip_actions' must be true or false, got " + value.dump());
      o.clip_actions = value.get<bool>();
    } else {
      return InvalidArgument("unknown pusht task option '" + key + "' (valid: friction, clip_actions)");
    }
  }
  return o;
}

PushTTask::PushTTask(const PushTOptions& options) : options_(options) {
  state_[kAgentX] = 256.0;
  state_[kAgentY] = 400.0;
  state_[kBlockX] = 256.0;
  state_[kBlockY] = 300.0;
}

void PushTTask::Reset(uint64_t seed) {
  for (uint64_t attempt = 0;; ++attempt) {
    float u[5];
    FillUniform(DeriveKey({kResetStream, seed, attempt}), u, 5);
    state_[kAgentX] = 50.0 + 400.0 * u[0];
    state_[kAgentY] = 50.0 + 400.0 * u[1];
    state_[kBlockX] = 100.0 + 300.0 * u[2];
    state_[kBlockY] = 100.0 + 300.0 * u[3];
    state_[kBlockAngle] = -std::numbers::pi + 2.0 * std::numbers::pi * u[4];
    state_[kAgentVx] = state_[kAgentVy] = 0.0;
    // Redraw while the agent overlaps the block (a 2 px gap keeps the first step
    // from starting in contact) or the T pokes into a wall (its stem can reach
    // 120 px from a block position near the edge of the range). Most draws
    // pass; 64 failures in a row practically never happen.
    const bool clear = DistanceToBlock(block_pose(), state_[kAgentX], state_[kAgentY]) > kAgentRadius + 2.0 &&
                       ClearOfWalls(block_pose());
    if (clear || attempt >= 64) return;
  }
}

Status PushTTask::SetState(const TaskState& state) {
  if (state.size() != kStateSize)
    return InvalidArgument("pusht state needs " + std::to_string(kStateSize) + " values, got " +
                           std::to_string(state.size()));
  for (size_t i = 0; i < state.size(); ++i)
    if (!std::isfinite(state[i])) return InvalidArgument("pusht state value " + std::to_string(i) + " is not finite");
  std::copy(state.begin(), state.end(), state_.begin());
  return Status::Ok();
}

void PushTTask::Step(const float* action) {
  double a[2];
  for (int i = 0; i < 2; ++i) {
    a[i] = std::isfinite(action[i]) ? static_cast<double>(action[i]) : 0.0;
    if (options_.clip_actions) a[i] = std::clamp(a[i], -1.0, 1.0);
  }
  const double tx = state_[kAgentX] + kActionScale * a[0];
  const double ty = state_[kAgentY] + kActionScale * a[1];

  // The agent is kinematic: contacts never change its motion, so its whole path
  // is integrated first, in double precision, exactly as the reference's rule
  // (velocity update, then position += velocity * dt).
  double px[kSubsteps + 1], py[kSubsteps + 1], vx[kSubsteps + 1], vy[kSubsteps + 1];
  px[0] = state_[kAgentX], py[0] = state_[kAgentY], vx[0] = state_[kAgentVx], vy[0] = state_[kAgentVy];
  double max_move = 0;
  for (int k = 0; k < kSubsteps; ++k) {
    vx[k + 1] = vx[k] + (kKp * (tx - px[k]) + kKv * (0.0 - vx[k])) * kDt;
    vy[k + 1] = vy[k] + (kKp * (ty - py[k]) + kKv * (0.0 - vy[k])) * kDt;
    px[k + 1] = px[k] + vx[k + 1] * kDt;
    py[k + 1] = py[k] + vy[k + 1] * kDt;
    max_move = std::max(max_move, std::hypot(vx[k + 1], vy[k + 1]) * kDt);
  }
  state_[kAgentX] = px[kSubsteps], state_[kAgentY] = py[kSubsteps];
  state_[kAgentVx] = vx[kSubsteps], state_[kAgentVy] = vy[kSubsteps];

  // Shortcut: if the agent's path never comes near the block and the block is
  // clear of the walls, nothing can push it and it stays exactly where it is.
  const BlockPose pose = block_pose();
  bool contact_possible = !ClearOfWalls(pose);
  const double clearance = kAgentRadius + max_move + 2.0;
  for (int k = 0; k <= kSubsteps && !contact_possible; ++k)
    contact_possible = DistanceToBlock(pose, px[k], py[k]) < clearance;
  if (!contact_possible) return;

  // A fresh world per env step: the step is a pure function of the state vector.
  if (!physics_) physics_.reset(new Physics);
  World* world = &physics_->world.emplace(pose, px[0], py[0], options_.friction);
  const b2Vec2 zero(0.0f, 0.0f);
  for (int k = 0; k < kSubsteps; ++k) {
    if (k > 0) world->agent->SetTransform(b2Vec2(ToMetres(px[k]), ToMetres(py[k])), 0.0f);
    world->agent->SetLinearVelocity(b2Vec2(ToMetres(vx[k + 1]), ToMetres(vy[k + 1])));
    // Quasi-static block: the reference engine's damping 0 keeps none of a body's
    // velocity from one step to the next, so the block moves only by what the
    // current substep's contacts impose. Zeroing its velocity before each
    // substep reproduces that (Box2D integrates velocity, solves contacts, then
    // moves the block by the solved velocity within the same substep).
    world->block->SetLinearVelocity(zero);
    world->block->SetAngularVelocity(0.0f);
    world->world.Step(static_cast<float>(kDt), kVelocityIterations, kPositionIterations);
  }
  const b2Vec2 p = world->block->GetPosition();  // the body origin, not the centre of gravity
  state_[kBlockX] = static_cast<double>(p.x) * kPixelsPerMetre;
  state_[kBlockY] = static_cast<double>(p.y) * kPixelsPerMetre;
  state_[kBlockAngle] = WrapAngle(static_cast<double>(world->block->GetAngle()));
}

bool PushTTask::IsSuccess(const TaskState& goal) const {
  if (goal.size() < kBlockAngle + 1) return false;
  double sq = 0;
  for (int i = kAgentX; i <= kBlockY; ++i) sq += (state_[i] - goal[i]) * (state_[i] - goal[i]);
  return std::sqrt(sq) < kSuccessDistance && std::abs(WrapAngle(state_[kBlockAngle] - goal[kBlockAngle])) < kSuccessAngle;
}

double PushTTask::Distance(const TaskState& goal) const {
  if (goal.size() < kBlockAngle + 1) return std::numeric_limits<double>::infinity();
  double sq = 0;
  for (int i = kAgentX; i <= kBlockY; ++i) sq += (state_[i] - goal[i]) * (state_[i] - goal[i]);
  return std::sqrt(sq) + kAngleWeight * std::abs(WrapAngle(state_[kBlockAngle] - goal[kBlockAngle]));
}

std::vector<float> PushTTask::ObservationState() const {
  std::vector<float> out(kStateSize);
  for (int i = 0; i < kStateSize; ++i) out[i] = static_cast<float>(state_[i]);
  return out;
}

std::unique_ptr<Task> PushTTask::Clone() const {
  auto copy = std::make_unique<PushTTask>(options_);
  copy->state_ = state_;
  return copy;
}

Status PushTTask::Render(int size, Image* out) { return Draw(size, nullptr, out); }

Status PushTTask::RenderDebug(int size, Image* out, const BlockPose& goal) const { return Draw(size, &goal, out); }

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

StatusOr<std::unique_ptr<Task>> NewPushTTask(const nlohmann::json& options) {
  PRISM_ASSIGN_OR_RETURN(PushTOptions o, PushTOptions::FromJson(options));
  return std::unique_ptr<Task>(std::make_unique<PushTTask>(o));
}

}  // namespace prism
