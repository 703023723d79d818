#include "common/evaluation/state_readout.h"

#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>

namespace prism {
namespace {

double WrappedAbs(double a) {
  double d = std::fmod(std::abs(a), 2 * std::numbers::pi);
  return d > std::numbers::pi ? 2 * std::numbers::pi - d : d;
}

}  // namespace

StatusOr<StateReadout> StateReadout::Fit(const Eigen::MatrixXf& embeddings, const Eigen::MatrixXd& states,
                                         const std::vector<int>& angle_columns, double ridge) {
  const Eigen::Index d = embeddings.rows(), n = embeddings.cols(), s = states.rows();
  if (states.cols() != n)
    return InvalidArgument("state read-out: " + std::to_string(n) + " embeddings but " + std::to_string(states.cols()) +
                           " states");
  if (n <= d + 1)
    return InvalidArgument("state read-out: needs more than " + std::to_string(d + 1) + " frames for " +
                           std::to_string(d) + "-wide embeddings, got " + std::to_string(n));
  if (!(ridge >= 0)) return InvalidArgument("state read-out: ridge must be >= 0");
  if (!embeddings.allFinite() || !states.allFinite()) return InvalidArgument("state read-out: non-finite values");
  StateReadout r;
  r.angle_.assign(static_cast<size_t>(s), false);
  for (int c : angle_columns) {
    if (c < 0 || c >= s)
      return InvalidArgument("state read-out: angle column " + std::to_string(c) + " outside the state's " +
                             std::to_string(s) + " columns");
    r.angle_[static_cast<size_t>(c)] = true;
  }
  Eigen::Index targets = 0;
  for (Eigen::Index c = 0; c < s; ++c) {
    r.target_of_.push_back(static_cast<int>(targets));
    targets += r.angle_[static_cast<size_t>(c)] ? 2 : 1;
  }
  Eigen::MatrixXd y(targets, n);
  for (Eigen::Index c = 0; c < s; ++c) {
    const Eigen::Index t = r.target_of_[static_cast<size_t>(c)];
    if (r.angle_[static_cast<size_t>(c)]) {
      y.row(t) = states.row(c).array().cos();
      y.row(t + 1) = states.row(c).array().sin();
    } else {
      y.row(t) = states.row(c);
    }
  }
  Eigen::MatrixXd x(d + 1, n);
  x.topRows(d) = embeddings.cast<double>();
  x.row(d).setOnes();
  Eigen::MatrixXd a = x * x.transpose();
  const double lambda = ridge * a.topLeftCorner(d, d).trace() / static_cast<double>(std::max<Eigen::Index>(d, 1));
  a.topLeftCorner(d, d).diagonal().array() += lambda;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  if (ldlt.info() != Eigen::Success) return Internal("state read-out: the normal equations did not factor");
  r.w_ = ldlt.solve(x * y.transpose()).transpose();
  if (!r.w_.allFinite()) return Internal("state read-out: the fit produced non-finite weights");
  return r;
}

Eigen::VectorXd StateReadout::Decode(const Eigen::Ref<const Eigen::VectorXf>& embedding) const {
  const Eigen::Index d = w_.cols() - 1;
  const Eigen::VectorXd y = w_.leftCols(d) * embedding.cast<double>() + w_.col(d);
  Eigen::VectorXd out(state_dim());
  for (int c = 0; c < state_dim(); ++c) {
    const Eigen::Index t = target_of_[static_cast<size_t>(c)];
    out(c) = angle_[static_cast<size_t>(c)] ? std::atan2(y(t + 1), y(t)) : y(t);
  }
  return out;
}

Eigen::VectorXd StateReadout::ColumnErrors(const Eigen::Ref<const Eigen::VectorXf>& embedding,
                                           const Eigen::Ref<const Eigen::VectorXd>& truth) const {
  Eigen::VectorXd e = Decode(embedding) - truth;
  for (int c = 0; c < state_dim(); ++c) e(c) = angle_[static_cast<size_t>(c)] ? WrappedAbs(e(c)) : std::abs(e(c));
  return e;
}

nlohmann::json ReadoutQuality::ToJson(const std::vector<std::string>& names) const {
  nlohmann::json j = nlohmann::json::object();
  for (size_t c = 0; c < mean_abs_error.size(); ++c)
    j[c < names.size() ? names[c] : std::to_string(c)] = {{"mean_abs_error", mean_abs_error[c]}, {"r2", r2[c]}};
  return j;
}

ReadoutQuality MeasureReadout(const StateReadout& readout, const Eigen::MatrixXf& embeddings,
                              const Eigen::MatrixXd& states) {
  const int s = readout.state_dim();
  const Eigen::Index n = embeddings.cols();
  ReadoutQuality q;
  q.mean_abs_error.assign(static_cast<size_t>(s), 0.0);
  q.r2.assign(static_cast<size_t>(s), 0.0);
  if (n == 0) return q;
  Eigen::MatrixXd decoded(s, n);
  for (Eigen::Index i = 0; i < n; ++i) decoded.col(i) = readout.Decode(embeddings.col(i));
  for (int c = 0; c < s; ++c) {
    double abs_sum = 0, sse = 0, sst = 0;
    if (readout.is_angle(c)) {
      const double mc = states.row(c).array().cos().mean(), ms = states.row(c).array().sin().mean();
      for (Eigen::Index i = 0; i < n; ++i) {
        const double t = states(c, i), p = decoded(c, i);
        abs_sum += WrappedAbs(p - t);
        sse += std::pow(std::cos(p) - std::cos(t), 2) + std::pow(std::sin(p) - std::sin(t), 2);
        sst += std::pow(std::cos(t) - mc, 2) + std::pow(std::sin(t) - ms, 2);
      }
    } else {
      const double m = states.row(c).mean();
      for (Eigen::Index i = 0; i < n; ++i) {
        abs_sum += std::abs(decoded(c, i) - states(c, i));
        sse += std::pow(decoded(c, i) - states(c, i), 2);
        sst += std::pow(states(c, i) - m, 2);
      }
    }
    q.mean_abs_error[static_cast<size_t>(c)] = abs_sum / static_cast<double>(n);
    q.r2[static_cast<size_t>(c)] = sst > 0 ? 1 - sse / sst : 0;
  }
  return q;
}

}  // namespace prism
