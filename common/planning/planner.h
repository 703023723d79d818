// The planner interface and the seam between planners and what scores them.
//
// Layout of an action sequence: a plan is an (H, B*A) tensor in normalised
// action space, flattened row-major into a vector of H*B*A floats: element
// (h, b, a) sits at h*B*A + b*A + a. A batch of K candidates is a column-major
// matrix of H*B*A rows and K columns (one candidate per column), so each
// candidate is contiguous and the whole batch feeds one GEMM per layer.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace prism {

// A diagonal Gaussian over flattened action sequences.
struct DiagonalGaussian {
  Eigen::VectorXf mean;
  Eigen::VectorXf stddev;
};

// "Roll these K sequences from the bound start state, return K costs."
// The learned world model and the true simulator both implement it. The start
// state and goal are bound by the implementation before Plan() is called; an
// implementation must be a pure function of (bound state, candidates).
class CostFunction {
 public:
  virtual ~CostFunction() = default;
  // candidates: (H*B*A) x K. costs: K entries, lower is better.
  virtual void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates,
                        Eigen::Ref<Eigen::VectorXf> costs) = 0;
};

struct PlanResult {
  Eigen::VectorXf plan;     // the final mean, H*B*A values, normalised action space
  Eigen::VectorXf stddev;   // the final sampling std (unchanged from init for MPPI)
  float best_cost = 0;      // lowest candidate cost of the last iteration
  int evaluations = 0;      // candidates scored (iterations * K)
};

// A sampling planner: J rounds of "sample K around (mean, std), score, update".
// Planners own their scratch buffers (sized by Reserve), so Plan() does not
// allocate once warmed up. A planner instance is not thread-safe; use one per thread.
class Planner {
 public:
  virtual ~Planner() = default;
  // Runs the configured iterations from `init`. All randomness is drawn from
  // `key` (see random.h): the result is a pure function of (init, key, cost).
  virtual void Plan(const DiagonalGaussian& init, uint64_t key, CostFunction& cost, PlanResult* out) = 0;
  // Clamps every sampled candidate into [low, high] (H*B*A values each, normalised
  // space) from the next Plan() on; empty vectors remove the box.
  virtual void SetBounds(Eigen::VectorXf low, Eigen::VectorXf high) = 0;
};

}  // namespace prism
