// StateReadout: a linear read-out of a task's low-dimensional state from embeddings, the
// probe's ruler for "which part of the state does the world model get wrong".
//
// An embedding error is a number in the embedding's own units; a read-out turns it into
// the task's units (PushT: pixels of the agent's and the block's positions, radians of
// the block's angle) so it can be set beside the success test's tolerances. It is fitted
// by ridge regression on embeddings of real frames and their ObservationState():
//   targets  y = the state's columns, each angle column a as the pair (cos a, sin a);
//   model    y ~ W [z; 1],  W = argmin sum ||y - W [z; 1]||^2 + lambda ||W_z||^2,
//            lambda = ridge * trace(Z Z^T) / D (the bias is not penalised);
//   decode   each plain column is its row of W [z; 1]; an angle is atan2(sin, cos).
// Two numbers separate what the read-out cannot see from what the model gets wrong:
// the read-out's error on a real frame's embedding (its floor: what a linear map of the
// encoder's embedding of that frame recovers) and its error on a predicted embedding
// against the true state the prediction stands for. A predicted error far above the
// floor is the predictor's; a floor near the task's tolerance is the encoder's (or the
// read-out's: a linear map is a lower bound on what the embedding holds, and the
// held-out R^2 says how much it recovers).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism {

class StateReadout {
 public:
  // Fits on `embeddings` (D x N) and `states` (S x N, ObservationState() columns); `angle_columns`
  // are indices into the S columns. Needs N > D + 1 and finite values; ridge >= 0.
  static StatusOr<StateReadout> Fit(const Eigen::MatrixXf& embeddings, const Eigen::MatrixXd& states,
                                    const std::vector<int>& angle_columns, double ridge = 1e-3);

  // The decoded state (S values; angles in [-pi, pi]). The embedding must have embed_dim() values.
  Eigen::VectorXd Decode(const Eigen::Ref<const Eigen::VectorXf>& embedding) const;
  // |decoded - truth| per column, angle columns compared modulo 2 pi (in [0, pi]).
  Eigen::VectorXd ColumnErrors(const Eigen::Ref<const Eigen::VectorXf>& embedding,
                               const Eigen::Ref<const Eigen::VectorXd>& truth) const;

  int embed_dim() const { return static_cast<int>(w_.cols()) - 1; }
  int state_dim() const { return static_cast<int>(angle_.size()); }
  bool is_angle(int column) const { return angle_[static_cast<size_t>(column)]; }

 private:
  Eigen::MatrixXd w_;           // targets x (D + 1)
  std::vector<bool> angle_;     // per state column
  std::vector<int> target_of_;  // per state column: its first target row (an angle's cos; its sin is the next)
};

// How well a read-out recovers the state on frames it was not fitted on: per column, the mean absolute error
// (angles modulo 2 pi) and R^2 (1 - SSE / SST over the held-out frames; an angle's over its (cos, sin) pair).
struct ReadoutQuality {
  std::vector<double> mean_abs_error, r2;
  nlohmann::json ToJson(const std::vector<std::string>& names) const;
};
// `embeddings` D x N (D = readout.embed_dim()), `states` S x N (S = readout.state_dim()).
ReadoutQuality MeasureReadout(const StateReadout& readout, const Eigen::MatrixXf& embeddings,
                              const Eigen::MatrixXd& states);

}  // namespace prism
