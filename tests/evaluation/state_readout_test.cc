#include "common/evaluation/state_readout.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "common/util/random.h"

namespace prism {
namespace {

// Embeddings that hold a state linearly: z = (x, y, cos a, sin a, noise...) mixed by a fixed matrix, so a linear
// read-out recovers x, y and the angle a exactly.
struct Synthetic {
  Eigen::MatrixXf z;
  Eigen::MatrixXd states;  // rows: x, a (angle), y
};

Synthetic Make(int n, uint64_t seed) {
  std::vector<float> u(static_cast<size_t>(n) * 5);
  FillUniform(seed, u.data(), u.size());
  Eigen::MatrixXd raw(6, n);
  Synthetic s;
  s.states.resize(3, n);
  for (int i = 0; i < n; ++i) {
    const double x = 100 * u[5 * i], y = -3 + 6 * u[5 * i + 1], a = -3 + 6 * u[5 * i + 2];
    s.states.col(i) << x, a, y;
    raw.col(i) << x, y, std::cos(a), std::sin(a), u[5 * i + 3], u[5 * i + 4];
  }
  std::vector<float> m(48);
  FillUniform(99, m.data(), m.size());  // one fixed mixing (full column rank almost surely)
  Eigen::MatrixXd mix(8, 6);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 6; ++c) mix(r, c) = 2.0 * m[static_cast<size_t>(6 * r + c)] - 1.0;
  s.z = (mix * raw).cast<float>();
  return s;
}

TEST(StateReadout, RecoversALinearlyEncodedStateAndItsAngle) {
  const Synthetic fit = Make(400, 1), held = Make(200, 2);
  auto r = StateReadout::Fit(fit.z, fit.states, {1}, 1e-9);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->state_dim(), 3);
  EXPECT_EQ(r->embed_dim(), 8);
  EXPECT_TRUE(r->is_angle(1));
  EXPECT_FALSE(r->is_angle(0));
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd e = r->ColumnErrors(held.z.col(i), held.states.col(i));
    EXPECT_LT(e.maxCoeff(), 1e-2) << e.transpose();
  }
  const ReadoutQuality q = MeasureReadout(*r, held.z, held.states);
  for (int c = 0; c < 3; ++c) EXPECT_GT(q.r2[c], 0.999) << c;
  EXPECT_LT(q.mean_abs_error[0], 1e-2);
  const nlohmann::json j = q.ToJson({"x", "a", "y"});
  EXPECT_TRUE(j.contains("a") && j["a"].contains("r2") && j["a"].contains("mean_abs_error"));
}

TEST(StateReadout, AnglesAreComparedModuloTwoPi) {
  const Synthetic fit = Make(400, 3);
  auto r = StateReadout::Fit(fit.z, fit.states, {1}, 1e-9);
  ASSERT_TRUE(r.ok());
  // Shift the truth's angle by whole turns (and across the -pi/pi seam): the error stays the decoded one.
  Eigen::VectorXd truth = fit.states.col(0);
  const double base = r->ColumnErrors(fit.z.col(0), truth)(1);
  truth(1) += 4 * std::numbers::pi;
  EXPECT_NEAR(r->ColumnErrors(fit.z.col(0), truth)(1), base, 1e-6);
  truth(1) = r->Decode(fit.z.col(0))(1) + std::numbers::pi + 0.25;  // half a turn and a bit away: 0.25 short of pi back
  EXPECT_NEAR(r->ColumnErrors(fit.z.col(0), truth)(1), std::numbers::pi - 0.25, 1e-6);
}

TEST(StateReadout, AReadoutOfNoiseExplainsNothingOnHeldOutFrames) {
  const Synthetic fit = Make(400, 4), held = Make(300, 5);
  // The same embeddings against states drawn independently of them.
  Eigen::MatrixXd noise(1, 400), held_noise(1, 300);
  std::vector<float> u(700);
  FillUniform(6, u.data(), u.size());
  for (int i = 0; i < 400; ++i) noise(0, i) = u[i];
  for (int i = 0; i < 300; ++i) held_noise(0, i) = u[400 + i];
  auto r = StateReadout::Fit(fit.z, noise, {});
  ASSERT_TRUE(r.ok());
  EXPECT_LT(MeasureReadout(*r, held.z, held_noise).r2[0], 0.1);
}

TEST(StateReadout, BadInputNamesTheProblem) {
  const Synthetic s = Make(50, 7);
  auto few = StateReadout::Fit(s.z.leftCols(9), s.states.leftCols(9), {});
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.status().message().find("needs more than 9 frames"), std::string::npos) << few.status().message();
  auto mismatch = StateReadout::Fit(s.z, s.states.leftCols(40), {});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("50 embeddings but 40 states"), std::string::npos);
  auto column = StateReadout::Fit(s.z, s.states, {3});
  ASSERT_FALSE(column.ok());
  EXPECT_NE(column.status().message().find("angle column 3 outside"), std::string::npos);
  Eigen::MatrixXf bad = s.z;
  bad(0, 0) = std::nanf("");
  EXPECT_FALSE(StateReadout::Fit(bad, s.states, {}).ok());
  EXPECT_FALSE(StateReadout::Fit(s.z, s.states, {}, -1).ok());
}

}  // namespace
}  // namespace prism
