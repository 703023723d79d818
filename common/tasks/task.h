// Task: one simulated environment (PushT on Box2D, Cube on MuJoCo), the single
// interface that data collection, evaluation, the oracle planner and the worker use.
//
// Invariants every task keeps:
//   * Reset(seed) is a pure function of the seed.
//   * SetState(GetState()) followed by the same actions reproduces the same
//     trajectory bit for bit (the state vector is the *full* simulator state).
//   * Render() of the same state gives the same bytes.
//   * Actions are raw env actions (not normalised), A values. Cube clips them to the
//     bounds (its actuators' ctrlrange); PushT executes them unclipped by default,
//     as the reference does, and clips with the task option "clip_actions".
// A Task instance is not thread-safe; use one per thread (Clone() makes another).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/util/image.h"
#include "common/util/status.h"

namespace prism {

// The full simulator state, opaque to everything but its task.
using TaskState = std::vector<double>;

class Task {
 public:
  virtual ~Task() = default;

  virtual std::string_view name() const = 0;
  virtual int action_dim() const = 0;
  // The simulator options this instance runs with, every field resolved (defaults
  // included): what datasets record in their "task_options" attribute, and what
  // MakeTask(name(), options()) reproduces.
  virtual nlohmann::json options() const { return nlohmann::json::object(); }

  // Per-dimension bounds of a raw env action (the expert's and the planner's box;
  // whether Step clips to them is the task's, see the header comment).
  virtual Eigen::VectorXf action_low() const = 0;
  virtual Eigen::VectorXf action_high() const = 0;

  // A random initial state drawn from `seed` (PushT: agent and block poses; Cube:
  // the cube's position on the table and the arm at home).
  virtual void Reset(uint64_t seed) = 0;
  virtual TaskState GetState() const = 0;
  // Fails (and changes nothing) if the vector has the wrong size or invalid values.
  virtual Status SetState(const TaskState& state) = 0;

  // Advances one env step (PushT: 10 physics substeps at 10 Hz; Cube: 25 at 20 Hz).
  virtual void Step(const float* action) = 0;

  // One physics substep without control, as the reference runs after writing a state "to take
  // effect" (the evaluation protocol's set_state_substep; common/contract/eval_protocol.h). PushT:
  // the agent moves by its velocity for dt = 0.01 s (no PD update) and pushes the block if it
  // touches it, so a state at rest is unchanged. Cube: nothing (the fact is the PushT env's).
  virtual void SettleAfterSetState() {}

  // RGB observation of the current state, size x size, without any goal overlay.
  virtual Status Render(int size, Image* out) = 0;
  // One line naming how Render draws (datasets record it in their "render_style" attribute, so a
  // set can be told from the reference's frames; docs/protocols.md item 7).
  virtual std::string render_style() const { return ""; }

  // The task's success test of the current state against a goal state.
  virtual bool IsSuccess(const TaskState& goal) const = 0;
  // A distance to the goal state in the task's natural units (PushT: the success
  // test's pixel norm plus a weighted angle term; Cube: cube-to-target metres);
  // the oracle planner's cost and the "final distance" of episode records.
  virtual double Distance(const TaskState& goal) const = 0;

  // The low-dimensional state stored in datasets (PushT: agent x, y, block x, y,
  // angle, agent vx, vy; Cube: see its header).
  virtual std::vector<float> ObservationState() const = 0;
  // Where the manipulated object's position sits in ObservationState() (PushT: block x, y in
  // pixels; Cube: cube x, y, z in metres), for dataset statistics such as the mean displacement.
  virtual std::vector<int> ObjectPositionColumns() const = 0;
  // Where the agent's own position sits in ObservationState() (PushT: agent x, y in pixels; Cube: the
  // end effector's x, y, z in metres), for reports that set the object against the agent (prism
  // distance-probe). Empty: the task has no separate agent.
  virtual std::vector<int> AgentPositionColumns() const { return {}; }
  // One name per ObservationState() value (PushT: agent_x, ..., agent_vy), for reports that speak of a
  // column (prism probe's state read-out), and the columns that hold angles in radians (PushT: block_angle;
  // Cube: ee_yaw), which such reports compare modulo 2 pi.
  virtual std::vector<std::string> ObservationStateNames() const = 0;
  virtual std::vector<int> ObservationAngleColumns() const = 0;

  // An independent instance with the same configuration (for another thread).
  virtual std::unique_ptr<Task> Clone() const = 0;
};

// Looks a task up by name ("pusht", "cube") and builds it with `options` (a JSON
// object; missing fields take their defaults, unknown ones are an error naming them;
// PushT: {"friction": number >= 0, "clip_actions": bool}, Cube: none). The error for
// an unknown task lists the valid names.
StatusOr<std::unique_ptr<Task>> MakeTask(std::string_view name,
                                         const nlohmann::json& options = nlohmann::json::object());
std::vector<std::string> TaskNames();

}  // namespace prism
