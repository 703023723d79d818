#include "common/tasks/pusht/pusht_task.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "common/tasks/pusht/pusht_physics.h"
#include "common/tasks/task_factories.h"
#include "common/util/random.h"

namespace prism {

using namespace pusht;

namespace {

constexpr uint64_t kResetStream = 0x5075736854526573ull;  // "PushTRes": the reset's key namespace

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

  MoveBlock(px, py, vx, vy, kSubsteps, max_move);
}

void PushTTask::SettleAfterSetState() {
  // The reference's _set_state ends with one space.step(dt): the kinematic agent moves by its
  // velocity (no PD update) and the block moves only if that pushes it. An agent at rest moves nothing
  // (and the state stays bit for bit, which a Box2D pass near the block would not guarantee).
  if (state_[kAgentVx] == 0.0 && state_[kAgentVy] == 0.0) return;
  double px[2] = {state_[kAgentX], 0}, py[2] = {state_[kAgentY], 0};
  double vx[2] = {state_[kAgentVx], state_[kAgentVx]}, vy[2] = {state_[kAgentVy], state_[kAgentVy]};
  px[1] = px[0] + vx[1] * kDt;
  py[1] = py[0] + vy[1] * kDt;
  state_[kAgentX] = px[1], state_[kAgentY] = py[1];
  MoveBlock(px, py, vx, vy, 1, std::hypot(vx[1], vy[1]) * kDt);
}

void PushTTask::MoveBlock(const double* px, const double* py, const double* vx, const double* vy, int substeps,
                          double max_move) {
  // Shortcut: if the agent's path never comes near the block and the block is
  // clear of the walls, nothing can push it and it stays exactly where it is.
  const BlockPose pose = block_pose();
  bool contact_possible = !ClearOfWalls(pose);
  const double clearance = kAgentRadius + max_move + 2.0;
  for (int k = 0; k <= substeps && !contact_possible; ++k)
    contact_possible = DistanceToBlock(pose, px[k], py[k]) < clearance;
  if (!contact_possible) return;

  // A fresh world per env step: the step is a pure function of the state vector.
  if (!physics_) physics_.reset(new Physics);
  World* world = &physics_->world.emplace(pose, px[0], py[0], options_.friction);
  const b2Vec2 zero(0.0f, 0.0f);
  for (int k = 0; k < substeps; ++k) {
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

StatusOr<std::unique_ptr<Task>> NewPushTTask(const nlohmann::json& options) {
  PRISM_ASSIGN_OR_RETURN(PushTOptions o, PushTOptions::FromJson(options));
  return std::unique_ptr<Task>(std::make_unique<PushTTask>(o));
}

}  // namespace prism
