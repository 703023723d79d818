#include "common/tasks/pusht/pusht_expert.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "common/tasks/task_factories.h"

namespace prism {

using namespace pusht;

namespace {

constexpr uint64_t kNoiseStream = 0x5075736854457870ull;  // "PushTExp": the noise's key namespace

// A contact point on the T's boundary (body coordinates) and its outward normal.
struct Contact {
  double x, y, nx, ny;
};
constexpr Contact kContacts[] = {
    // top of the bar
    {-50, 0, 0, -1}, {-25, 0, 0, -1}, {0, 0, 0, -1}, {25, 0, 0, -1}, {50, 0, 0, -1},
    // ends of the bar
    {-60, 15, -1, 0}, {60, 15, 1, 0},
    // underside of the bar, either side of the stem
    {-40, 30, 0, 1}, {40, 30, 0, 1},
    // sides of the stem
    {-15, 65, -1, 0}, {-15, 90, -1, 0}, {-15, 112, -1, 0}, {15, 65, 1, 0}, {15, 90, 1, 0}, {15, 112, 1, 0},
    // bottom of the stem
    {0, 120, 0, 1},
};
constexpr double kTurns[] = {-0.45, 0.0, 0.45};  // push direction = inward normal turned by these (rad)
constexpr double kSpeeds[] = {0.25, 0.5};        // action magnitudes while pushing
constexpr double kGap = 6.0;                      // pre-push gap between the agent and the surface, px
constexpr int kMaxPushSteps = 10;
constexpr double kStepCost = 0.03;    // score per env step, in units of the normalised pose error
constexpr double kReachedScore = -100.0;
constexpr double kArrive = 3.0;        // px: close enough to the pre-push point
constexpr int kMaxApproachSteps = 40;  // give up and decide again after this many
// The T's farthest point from its centre of gravity (0, 45) is a stem corner (15, 120).
constexpr double kBlockRadius = 76.5;
constexpr double kOrbitRadius = kBlockRadius + kAgentRadius + 10.0;
constexpr double kOrbitStep = 45.0;    // px of arc per approach step when circling the block
constexpr double kMinCoord = 12.0, kMaxCoord = kWorldSize - 12.0;  // keep the agent in view

// The pose error the expert minimises: each term in units of its success threshold.
double PoseError(const TaskState& s, const BlockPose& goal) {
  return std::hypot(s[kBlockX] - goal.x, s[kBlockY] - goal.y) / kSuccessDistance +
         std::abs(WrapAngle(s[kBlockAngle] - goal.angle)) / kSuccessAngle;
}

// Goal reached with a margin, so that a planned success survives small differences in execution.
bool ReachedWithMargin(const TaskState& s, const BlockPose& goal, double margin = 0.7) {
  return std::hypot(s[kBlockX] - goal.x, s[kBlockY] - goal.y) < margin * kSuccessDistance &&
         std::abs(WrapAngle(s[kBlockAngle] - goal.angle)) < margin * kSuccessAngle;
}

// Detour poses: the bar's midpoint in [130, 382]^2 keeps the whole T (120 px long) off the walls.
constexpr double kDetourLow = 130.0, kDetourHigh = 382.0;
constexpr double kDetourMargin = 2.0;   // a detour pose counts as reached at twice the success thresholds
constexpr int kMaxDetourSteps = 150;    // then the expert heads for the goal anyway

BlockPose PoseOf(const TaskState& s) { return {s[kBlockX], s[kBlockY], s[kBlockAngle]}; }

// Whether the block moved noticeably (resting against a wall it may creep by float ulps).
bool Disturbed(const BlockPose& before, const BlockPose& after) {
  return std::hypot(after.x - before.x, after.y - before.y) > 0.5 || std::abs(WrapAngle(after.angle - before.angle)) > 0.01;
}

void CentreOfGravity(const BlockPose& p, double* x, double* y) {
  *x = p.x - std::sin(p.angle) * kCogY;
  *y = p.y + std::cos(p.angle) * kCogY;
}

// Whether the agent's disc can travel from a to b keeping `clearance` from the
// T's centre (sampled every 2 px along the segment).
bool SegmentClear(const BlockPose& pose, double ax, double ay, double bx, double by, double clearance) {
  const double len = std::hypot(bx - ax, by - ay);
  const int n = std::max(1, static_cast<int>(std::ceil(len / 2.0)));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    if (DistanceToBlock(pose, ax + t * (bx - ax), ay + t * (by - ay)) < clearance) return false;
  }
  return true;
}

// One env step of the agent's PD rule is linear in (position, velocity, target)
// per axis: (x1, v1) = A (x0, v0) + B T. TwoStepTarget() solves for the target
// of this step that, followed by one more, stops the agent at w (a two-step
// deadbeat law); it gets the agent there in about 2 steps instead of the ~7 a
// fixed target takes.
struct AgentModel {
  double a[2][2], b[2];
  double c_x, c_v, c_w;  // T1 = c_x x0 + c_v v0 + c_w w

  AgentModel() {
    auto step = [](double x, double v, double t, double* xo, double* vo) {
      for (int k = 0; k < kSubsteps; ++k) {
        v += (kKp * (t - x) + kKv * (0.0 - v)) * kDt;
        x += v * kDt;
      }
      *xo = x, *vo = v;
    };
    step(1, 0, 0, &a[0][0], &a[1][0]);
    step(0, 1, 0, &a[0][1], &a[1][1]);
    step(0, 0, 1, &b[0], &b[1]);
    // Two steps: (x2, v2) = A^2 s0 + A B T1 + B T2 = (w, 0).
    double a2[2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) a2[i][j] = a[i][0] * a[0][j] + a[i][1] * a[1][j];
    const double ab[2] = {a[0][0] * b[0] + a[0][1] * b[1], a[1][0] * b[0] + a[1][1] * b[1]};
    // Cramer's rule on [ab b] (T1, T2) = r, keeping T1 = (r0 b1 - r1 b0) / det.
    const double det = ab[0] * b[1] - ab[1] * b[0];
    // r = (w - a2[0] . s0, -a2[1] . s0)
    c_w = b[1] / det;
    c_x = (-a2[0][0] * b[1] + a2[1][0] * b[0]) / det;
    c_v = (-a2[0][1] * b[1] + a2[1][1] * b[0]) / det;
  }
};

const AgentModel& Model() {
  static const AgentModel model;
  return model;
}

// The action that heads the agent at (ax, ay) with velocity (vx, vy) to a stop at (wx, wy).
void ActionTowards(double ax, double ay, double vx, double vy, double wx, double wy, double max_norm, float* action) {
  const AgentModel& m = Model();
  double dx = (m.c_x * ax + m.c_v * vx + m.c_w * wx - ax) / kActionScale;
  double dy = (m.c_x * ay + m.c_v * vy + m.c_w * wy - ay) / kActionScale;
  const double norm = std::hypot(dx, dy);
  if (norm > max_norm) dx *= max_norm / norm, dy *= max_norm / norm;  // saturate keeping the direction
  action[0] = static_cast<float>(dx);
  action[1] = static_cast<float>(dy);
}

}  // namespace

void PushTExpert::Begin(const Task& task, uint64_t seed) {
  sim_ = task.Clone();
  noise_key_ = DeriveKey({kNoiseStream, seed});
  noise_ = options_.EpisodeNoise(seed);
  goal_ = kGoalPose;
  detour_ = false;
  detour_steps_ = 0;
  if (options_.detour_probability > 0) {
    float u[4];
    FillUniform(DeriveKey({kNoiseStream, seed, 0xDE7u}), u, 4);
    if (u[0] < options_.detour_probability) {
      detour_ = true;
      goal_ = {kDetourLow + (kDetourHigh - kDetourLow) * u[1], kDetourLow + (kDetourHigh - kDetourLow) * u[2],
               -std::numbers::pi + 2 * std::numbers::pi * u[3]};
    }
  }
  step_ = 0;
  mode_ = Mode::kPlan;
  plan_ = Push{};
  mode_steps_ = 0;
  decisions_ = 0;
}

double PushTExpert::Rollout(const TaskState& start, double dir_x, double dir_y, double speed, int* best_steps) {
  (void)sim_->SetState(start);  // a state the task produced: always valid
  const float action[2] = {static_cast<float>(dir_x * speed), static_cast<float>(dir_y * speed)};
  double best = std::numeric_limits<double>::infinity();
  *best_steps = 1;
  for (int k = 1; k <= kMaxPushSteps; ++k) {
    sim_->Step(action);
    const TaskState s = sim_->GetState();
    const bool reached = detour_ ? ReachedWithMargin(s, goal_, kDetourMargin) : ReachedWithMargin(s, goal_);
    const double score = (reached ? kReachedScore : PoseError(s, goal_)) + kStepCost * k;
    if (score < best) best = score, *best_steps = k;
    if (reached || score > best + 2.0) break;  // done, or pushing the wrong way
  }
  return best;
}

int PushTExpert::SimulateApproach(const TaskState& s, const Push& target, TaskState* arrival) {
  (void)sim_->SetState(s);  // a state the task produced: always valid
  TaskState now = s;
  for (int steps = 0; steps <= kMaxApproachSteps; ++steps) {
    double wx, wy;
    if (!ApproachWaypoint(now, target, &wx, &wy)) {
      *arrival = now;
      return steps;
    }
    float action[2];
    ActionTowards(now[kAgentX], now[kAgentY], now[kAgentVx], now[kAgentVy], wx, wy, options_.pace, action);
    sim_->Step(action);
    now = sim_->GetState();
    if (Disturbed(PoseOf(s), PoseOf(now))) return -1;
  }
  return -1;
}

bool PushTExpert::Plan(const TaskState& s) {
  ++decisions_;
  const BlockPose pose = PoseOf(s);
  const double c = std::cos(pose.angle), sn = std::sin(pose.angle);
  const double ax = s[kAgentX], ay = s[kAgentY];
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  Push choice;

  for (const Contact& k : kContacts) {
    Push target;
    target.normal_x = c * k.nx - sn * k.ny, target.normal_y = sn * k.nx + c * k.ny;
    target.start_x = pose.x + c * k.x - sn * k.y + target.normal_x * (kAgentRadius + kGap);
    target.start_y = pose.y + sn * k.x + c * k.y + target.normal_y * (kAgentRadius + kGap);
    if (target.start_x < kMinCoord || target.start_x > kMaxCoord || target.start_y < kMinCoord ||
        target.start_y > kMaxCoord)
      continue;
    // Another part of the T in the way of the pre-push point.
    if (DistanceToBlock(pose, target.start_x, target.start_y) < kAgentRadius + kGap - 0.5) continue;
    TaskState arrival;
    const int approach_steps = SimulateApproach(s, target, &arrival);
    if (approach_steps < 0) continue;
    for (double turn : kTurns) {
      target.dir_x = -(std::cos(turn) * target.normal_x - std::sin(turn) * target.normal_y);
      target.dir_y = -(std::sin(turn) * target.normal_x + std::cos(turn) * target.normal_y);
      for (double base_speed : kSpeeds) {
        const double speed = base_speed * options_.pace;
        int steps = 0;
        const double score = Rollout(arrival, target.dir_x, target.dir_y, speed, &steps) + kStepCost * approach_steps;
        if (score < best) {
          best = score, found = true;
          choice = target;
          choice.speed = speed, choice.steps = steps, choice.from_here = false;
        }
      }
    }
  }
  // Keep pushing from where the agent is, in about the same direction as before.
  if (plan_.steps > 0 && DistanceToBlock(pose, ax, ay) < kAgentRadius + 8.0) {
    for (double turn : {-0.3, 0.0, 0.3}) {
      const double dx = std::cos(turn) * plan_.dir_x - std::sin(turn) * plan_.dir_y;
      const double dy = std::sin(turn) * plan_.dir_x + std::cos(turn) * plan_.dir_y;
      for (double base_speed : kSpeeds) {
        const double speed = base_speed * options_.pace;
        int steps = 0;
        const double score = Rollout(s, dx, dy, speed, &steps);
        if (score < best) {
          best = score, found = true;
          choice = Push{ax, ay, plan_.normal_x, plan_.normal_y, dx, dy, speed, steps, true};
        }
      }
    }
  }
  if (found) {
    plan_ = choice;
    planned_pose_ = pose;
  }
  return found;
}

bool PushTExpert::ApproachWaypoint(const TaskState& s, const Push& target, double* wx, double* wy) {
  const BlockPose pose = PoseOf(s);
  const double ax = s[kAgentX], ay = s[kAgentY];
  if (std::hypot(target.start_x - ax, target.start_y - ay) < kArrive) return false;
  if (SegmentClear(pose, ax, ay, target.start_x, target.start_y, kAgentRadius + 2.0)) {
    *wx = target.start_x, *wy = target.start_y;
    return true;
  }
  double cx, cy;
  CentreOfGravity(pose, &cx, &cy);
  if (DistanceToBlock(pose, ax, ay) < kAgentRadius + 5.0) {
    // Touching (after a push): back off radially from the centre of gravity,
    // which for a T leads away from the block from any contact.
    const double r = std::max(1e-9, std::hypot(ax - cx, ay - cy));
    *wx = ax + 20.0 * (ax - cx) / r, *wy = ay + 20.0 * (ay - cy) / r;
  } else {
    // Staging point: out along the contact normal until outside the orbit circle.
    const double ox = target.start_x - cx, oy = target.start_y - cy;
    const double proj = ox * target.normal_x + oy * target.normal_y;
    const double len = proj * proj - (ox * ox + oy * oy - kOrbitRadius * kOrbitRadius);
    const double out = std::max(0.0, -proj + std::sqrt(std::max(0.0, len))) + 2.0;
    const double sx = target.start_x + target.normal_x * out, sy = target.start_y + target.normal_y * out;
    if (SegmentClear(pose, ax, ay, sx, sy, kAgentRadius + 2.0)) {
      *wx = sx, *wy = sy;
    } else {
      // Circle the block the short way round towards the staging point.
      const double from = std::atan2(ay - cy, ax - cx), to = std::atan2(sy - cy, sx - cx);
      const double delta = WrapAngle(to - from);
      const double radius = std::max(kOrbitRadius, std::hypot(ax - cx, ay - cy));
      const double turn = std::copysign(std::min(std::abs(delta), kOrbitStep / radius), delta);
      *wx = cx + radius * std::cos(from + turn), *wy = cy + radius * std::sin(from + turn);
    }
  }
  *wx = std::clamp(*wx, kMinCoord, kMaxCoord);
  *wy = std::clamp(*wy, kMinCoord, kMaxCoord);
  return true;
}

bool PushTExpert::Act(const Task& task, float* action) {
  action[0] = action[1] = 0.0f;
  const TaskState s = task.GetState();
  if (s.size() != kStateSize) return false;
  if (detour_ && (ReachedWithMargin(s, goal_, kDetourMargin) || detour_steps_ >= kMaxDetourSteps)) {
    detour_ = false;  // the intermediate pose is done: on to the goal
    goal_ = kGoalPose;
    mode_ = Mode::kPlan;
    plan_ = Push{};
  }
  if (!detour_ && BlockPoseReached(s)) return false;
  if (detour_) ++detour_steps_;
  if (!sim_) sim_ = task.Clone();

  bool chosen = false;
  for (int guard = 0; guard < 4 && !chosen; ++guard) {
    switch (mode_) {
      case Mode::kPlan:
        if (!Plan(s)) {
          // No reachable contact (rare: the agent is boxed in near a wall, say):
          // back away from the block's centre and decide again next step.
          double cx, cy;
          CentreOfGravity(PoseOf(s), &cx, &cy);
          const double r = std::max(1e-9, std::hypot(s[kAgentX] - cx, s[kAgentY] - cy));
          const double wx = std::clamp(s[kAgentX] + 30.0 * (s[kAgentX] - cx) / r, kMinCoord, kMaxCoord);
          const double wy = std::clamp(s[kAgentY] + 30.0 * (s[kAgentY] - cy) / r, kMinCoord, kMaxCoord);
          ActionTowards(s[kAgentX], s[kAgentY], s[kAgentVx], s[kAgentVy], wx, wy, options_.pace, action);
          chosen = true;
          break;
        }
        mode_ = plan_.from_here ? Mode::kPush : Mode::kApproach;
        mode_steps_ = 0;
        break;
      case Mode::kApproach: {
        double wx, wy;
        if (Disturbed(planned_pose_, PoseOf(s)) || mode_steps_ >= kMaxApproachSteps) {
          mode_ = Mode::kPlan;
        } else if (!ApproachWaypoint(s, plan_, &wx, &wy)) {
          mode_ = Mode::kPush;
          mode_steps_ = 0;
        } else {
          ActionTowards(s[kAgentX], s[kAgentY], s[kAgentVx], s[kAgentVy], wx, wy, options_.pace, action);
          ++mode_steps_;
          chosen = true;
        }
        break;
      }
      case Mode::kPush:
        if (mode_steps_ >= plan_.steps) {
          mode_ = Mode::kPlan;
        } else {
          action[0] = static_cast<float>(plan_.dir_x * plan_.speed);
          action[1] = static_cast<float>(plan_.dir_y * plan_.speed);
          ++mode_steps_;
          chosen = true;
        }
        break;
    }
  }

  if (noise_ > 0) {
    float z[2];
    FillStandardNormal(DeriveKey({noise_key_, step_}), z, 2, &scratch_);
    for (int i = 0; i < 2; ++i) action[i] += static_cast<float>(noise_) * z[i];
  }
  for (int i = 0; i < 2; ++i) action[i] = std::clamp(action[i], -1.0f, 1.0f);
  ++step_;
  return true;
}

std::unique_ptr<Expert> NewPushTExpert(const ExpertOptions& options) { return std::make_unique<PushTExpert>(options); }

}  // namespace prism
