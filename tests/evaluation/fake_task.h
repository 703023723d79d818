// A tiny deterministic task for testing datasets and the evaluation machinery
// without a physics engine: a point in the unit square moved by 0.02 * action.
#pragma once

#include <cmath>

#include "common/tasks/expert.h"
#include "common/tasks/task.h"
#include "common/util/random.h"

namespace prism::testing {

class PointTask final : public Task {
 public:
  std::string_view name() const override { return "point"; }
  int action_dim() const override { return 2; }
  Eigen::VectorXf action_low() const override { return Eigen::Vector2f(-1, -1); }
  Eigen::VectorXf action_high() const override { return Eigen::Vector2f(1, 1); }
  void Reset(uint64_t seed) override {
    float u[2];
    FillUniform(seed, u, 2);
    x_ = 0.2 + 0.6 * u[0];
    y_ = 0.2 + 0.6 * u[1];
  }
  TaskState GetState() const override { return {x_, y_}; }
  Status SetState(const TaskState& s) override {
    if (s.size() != 2 || !std::isfinite(s[0]) || !std::isfinite(s[1])) return InvalidArgument("point state is 2 finite values");
    x_ = s[0];
    y_ = s[1];
    return Status::Ok();
  }
  void Step(const float* a) override {
    x_ = std::clamp(x_ + 0.02 * std::clamp(a[0], -1.0f, 1.0f), 0.0, 1.0);
    y_ = std::clamp(y_ + 0.02 * std::clamp(a[1], -1.0f, 1.0f), 0.0, 1.0);
  }
  Status Render(int size, Image* out) override {
    *out = Image(size, size);
    const int px = std::min(size - 1, static_cast<int>(x_ * size)), py = std::min(size - 1, static_cast<int>(y_ * size));
    out->pixel(py, px)[0] = 255;
    return Status::Ok();
  }
  bool IsSuccess(const TaskState& g) const override { return Distance(g) < 0.05; }
  double Distance(const TaskState& g) const override { return std::hypot(x_ - g[0], y_ - g[1]); }
  std::vector<float> ObservationState() const override { return {float(x_), float(y_)}; }
  std::vector<int> ObjectPositionColumns() const override { return {0, 1}; }
  std::vector<std::string> ObservationStateNames() const override { return {"x", "y"}; }
  std::vector<int> ObservationAngleColumns() const override { return {}; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<PointTask>(*this); }
  void SettleAfterSetState() override { ++settles; }
  int settles = 0;  // SettleAfterSetState calls (the protocol's set_state_substep)

 private:
  double x_ = 0.5, y_ = 0.5;
};

// Moves straight to a random target in [0.1, 0.9]^2; done when within 0.02.
class PointExpert final : public Expert {
 public:
  void Begin(const Task&, uint64_t seed) override {
    float u[2];
    FillUniform(DeriveKey({seed, 1}), u, 2);
    tx_ = 0.1 + 0.8 * u[0];
    ty_ = 0.1 + 0.8 * u[1];
  }
  bool Act(const Task& task, float* a) override {
    const TaskState s = task.GetState();
    if (std::hypot(tx_ - s[0], ty_ - s[1]) < 0.02) return false;
    a[0] = static_cast<float>(std::clamp((tx_ - s[0]) / 0.02, -1.0, 1.0));
    a[1] = static_cast<float>(std::clamp((ty_ - s[1]) / 0.02, -1.0, 1.0));
    return true;
  }
  bool Succeeded(const Task& task) const override {
    const TaskState s = task.GetState();
    return std::hypot(tx_ - s[0], ty_ - s[1]) < 0.03;
  }
  std::vector<double> GoalVector() const override { return {tx_, ty_}; }

 private:
  double tx_ = 0, ty_ = 0;
};

}  // namespace prism::testing
