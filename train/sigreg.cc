#include "train/sigreg.h"

namespace prism::train {

torch::Tensor SigReg(const torch::Tensor& z, const SigRegOptions& o) {
  const int64_t n = z.size(0), d = z.size(1);
  torch::Tensor dirs = torch::randn({d, o.directions}, z.options());
  dirs = dirs / dirs.norm(2, 0, true);
  torch::Tensor x = torch::matmul(z, dirs);                                  // (N, M)
  torch::Tensor t = torch::linspace(0.0, o.t_max, o.knots, z.options());   // (K)
  torch::Tensor tx = x.unsqueeze(2) * t.view({1, 1, -1});                    // (N, M, K)
  torch::Tensor ecf_cos = torch::cos(tx).mean(0);                            // (M, K)
  torch::Tensor ecf_sin = torch::sin(tx).mean(0);
  torch::Tensor phi = torch::exp(-0.5 * t * t);                              // (K)
  torch::Tensor err = (ecf_cos - phi).square() + ecf_sin.square();
  const double dt = o.t_max / (o.knots - 1);
  torch::Tensor w = torch::full({o.knots}, dt, z.options());
  w[0] = dt / 2;
  w[o.knots - 1] = dt / 2;
  return (err * (w * phi).view({1, -1})).sum(1).mean() * static_cast<double>(n);
}

}  // namespace prism::train
