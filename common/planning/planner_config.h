// PlannerConfig: every planner hyper-parameter in one place, with the paper's
// defaults (protocol.md section 1), overridable from JSON.
//
// Units: actions live in StandardScaler-normalised space, so sigma_pi = 1 is
// "one dataset standard deviation". A plan covers horizon * action_block env
// steps; each plan-step ("block") holds action_block env actions.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "common/util/precision.h"
#include "common/util/status.h"

namespace prism {

struct PlannerConfig {
  int iterations = 30;        // J: sampling/update rounds per plan call
  int horizon = 5;            // H: plan-steps (blocks) per plan
  int action_block = 5;       // B: env steps per block (the world model's frame-skip)
  int samples = 128;          // K: candidates per iteration, candidate 0 = current mean
  float temperature = 0.5f;   // lambda: MPPI softmax temperature
  int topk = 30;              // MPPI: candidates averaged (0 = all); CEM: elites
  float sigma_pi = 1.0f;      // the planner's default sampling std
  float sigma_floor = 0.05f;  // lower clamp of the fused std and of CEM's refit std
  float prior_scale = 1.0f;   // s: the prior's std is multiplied by s before fusion
  int receding_horizon = 0;   // blocks executed per plan call before replanning; 0 = all H
  // Clamp every sampled candidate to the task's action box (mapped into normalised
  // space), so the world model never scores an action the simulator would clip.
  // Off by default: the reference stack samples unbounded (see docs/MODELS.md).
  // Takes effect where the caller knows the task (eval, probe, workers), not in
  // `prism bench plan`, whose random models have no action scaler.
  bool clip_actions = false;
  // The world-model rollout's GEMM precision ("fp32" | "bf16", common/nn/small_gemm.h). bf16 runs
  // only where the CPU has AVX512-BF16 and falls back to fp32 elsewhere (plan-call stats and
  // `prism bench plan` report what ran). Written by ToJson only when not fp32, so every existing
  // configuration keeps its JSON (and the identities built from it).
  Precision precision = Precision::kFp32;

  // Set by the evaluation protocol (common/contract/eval_protocol.h), not by planner JSON: they are
  // properties of how the reference stack runs the planner, switched together by protocol mode.
  //   cem_std_floor     CEM clamps its refit std at sigma_floor (false: no clamp, the reference
  //                     solver; the protocol switch turns it off for vanilla CEM only, PRISM-CEM
  //                     keeps the floor that belongs to PRISM)
  //   observed_history  real embeddings given to the predictor at plan time, the rest of its
  //                     history padded with the oldest of them (0: the world model's full history)
  //   shift_warm_start  each plan call's default mean is the unexecuted tail of the previous plan,
  //                     zero-padded (the reference's warm start); false: mu_pi = 0 at every call
  bool cem_std_floor = true;
  int observed_history = 0;
  bool shift_warm_start = false;

  // Blocks executed per plan call (receding_horizon, or horizon when 0).
  int ExecutedBlocks() const { return receding_horizon == 0 ? horizon : receding_horizon; }
  // Number of actions in a flattened plan of action dimension A: H * B * A.
  int PlanSize(int action_dim) const { return horizon * action_block * action_dim; }

  // Checks ranges; the message names the offending field and its value.
  Status Validate() const;

  // Applies the fields present in `overrides` (a JSON object) on top of *this.
  // Unknown keys and wrong types are errors, so a typo never silently runs defaults.
  Status ApplyJson(const nlohmann::json& overrides);
  nlohmann::json ToJson() const;
};

}  // namespace prism
