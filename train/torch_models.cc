#include "train/torch_models.h"

#include "common/nn/safetensors.h"

namespace prism::train {
namespace nn = torch::nn;

namespace {
torch::Tensor Activate(Activation a, const torch::Tensor& x) {
  switch (a) {
    case Activation::kGelu: return torch::gelu(x);
    case Activation::kSilu: return torch::silu(x);
    case Activation::kRelu: return torch::relu(x);
  }
  return x;
}
}  // namespace

EncoderImpl::EncoderImpl(const WorldModelConfig& c) : activation(c.encoder_activation), pool(c.encoder_pool) {
  convs = register_module("convs", nn::ModuleList());
  bns = register_module("bns", nn::ModuleList());
  int in = 3;
  for (int ch : c.encoder_channels) {
    convs->push_back(nn::Conv2d(nn::Conv2dOptions(in, ch, c.encoder_kernel).stride(c.encoder_stride).padding(c.encoder_padding)));
    bns->push_back(nn::BatchNorm2d(ch));
    in = ch;
  }
  fc = register_module("fc", nn::Linear(c.EncoderFeatureWidth(), c.embed_dim));
  if (pool == EncoderPool::kSpatialSoftmax) {
    // u_k = (2k + 1) / S - 1; row i*S + j of the grid is cell (i, j): [u_j, u_i] (x, then y).
    const int size = c.EncoderMapSize();
    torch::Tensor u = (torch::arange(size, torch::kFloat32) * 2 + 1) / size - 1;
    grid = torch::stack({u.repeat({size}), u.repeat_interleave(size)}, 1);
  }
}

torch::Tensor EncoderImpl::forward(torch::Tensor x) {
  for (size_t i = 0; i < convs->size(); ++i) {
    x = convs[i]->as<nn::Conv2d>()->forward(x);
    x = bns[i]->as<nn::BatchNorm2d>()->forward(x);
    x = Activate(activation, x);
  }
  if (pool == EncoderPool::kSpatialSoftmax) {
    torch::Tensor p = torch::softmax(x.flatten(2), 2);                // (N, C, S*S)
    return fc->forward(torch::matmul(p, grid.to(x.device())).flatten(1));  // (N, C, 2) -> (N, 2C)
  }
  return fc->forward(x.flatten(1));
}

PredictorBlockImpl::PredictorBlockImpl(int in, int out) {
  fc = register_module("fc", nn::Linear(in, out));
  norm = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({out})));
}

PredictorImpl::PredictorImpl(const WorldModelConfig& c) : embed_dim(c.embed_dim) {
  blocks = register_module("blocks", nn::ModuleList());
  int in = c.history * c.embed_dim + c.action_embed;
  for (int i = 0; i < c.predictor_depth; ++i) {
    blocks->push_back(PredictorBlock(in, c.predictor_hidden));
    in = c.predictor_hidden;
  }
  out = register_module("out", nn::Linear(c.predictor_hidden, c.embed_dim));
}

torch::Tensor PredictorImpl::forward(torch::Tensor history, torch::Tensor action_embedding) {
  torch::Tensor x = torch::cat({history, action_embedding}, 1);
  for (size_t i = 0; i < blocks->size(); ++i) {
    auto* b = blocks[i]->as<PredictorBlockImpl>();
    x = torch::gelu(b->norm->forward(b->fc->forward(x)));
  }
  return history.narrow(1, history.size(1) - embed_dim, embed_dim) + out->forward(x);
}

TorchWorldModelImpl::TorchWorldModelImpl(const WorldModelConfig& c) : config(c) {
  encoder = register_module("encoder", Encoder(c));
  projector = register_module("projector", nn::Sequential(nn::Linear(c.embed_dim, c.projector_hidden),
                                                          nn::BatchNorm1d(c.projector_hidden), nn::GELU(),
                                                          nn::Linear(c.projector_hidden, c.embed_dim)));
  action_encoder = register_module("action_encoder",
                                   nn::Sequential(nn::Linear(c.action_block * c.action_dim, c.action_hidden), nn::SiLU(),
                                                  nn::Linear(c.action_hidden, c.action_embed)));
  predictor = register_module("predictor", Predictor(c));
}

torch::Tensor TorchWorldModelImpl::Preprocess(const torch::Tensor& pixels) {
  static const torch::Tensor mean = torch::tensor({0.485f, 0.456f, 0.406f}).view({1, 3, 1, 1});
  static const torch::Tensor stdv = torch::tensor({0.229f, 0.224f, 0.225f}).view({1, 3, 1, 1});
  return (pixels.permute({0, 3, 1, 2}).to(torch::kFloat32).div(255.0f) - mean) / stdv;
}

torch::Tensor TorchWorldModelImpl::Encode(const torch::Tensor& images) { return projector->forward(encoder->forward(images)); }
torch::Tensor TorchWorldModelImpl::EncodeActions(const torch::Tensor& blocks) { return action_encoder->forward(blocks); }

torch::Tensor TorchWorldModelImpl::Step(const torch::Tensor& history, const torch::Tensor& block) {
  return predictor->forward(history, EncodeActions(block));
}

torch::Tensor TorchWorldModelImpl::Rollout(const torch::Tensor& history, const torch::Tensor& plan) {
  const int64_t d = config.embed_dim, h = config.history, ba = config.action_block * config.action_dim;
  const int64_t steps = plan.size(1) / ba;
  std::vector<torch::Tensor> zs;
  for (int64_t i = 0; i < h; ++i) zs.push_back(history.narrow(1, i * d, d));
  for (int64_t s = 0; s < steps; ++s) {
    torch::Tensor hist = torch::cat(std::vector<torch::Tensor>(zs.end() - h, zs.end()), 1);
    zs.push_back(Step(hist, plan.narrow(1, s * ba, ba)));
  }
  return zs.back();
}

TorchPriorHeadImpl::TorchPriorHeadImpl(const PriorHeadConfig& c) : config(c) {
  net = register_module("net", nn::Sequential(nn::Linear(2 * c.embed_dim, c.hidden), nn::GELU(), nn::Linear(c.hidden, c.hidden),
                                              nn::GELU(), nn::Linear(c.hidden, 2 * c.output_size())));
}

std::pair<torch::Tensor, torch::Tensor> TorchPriorHeadImpl::forward(const torch::Tensor& z, const torch::Tensor& z_goal) {
  torch::Tensor out = net->forward(torch::cat({z, z_goal}, 1));
  const int64_t n = config.output_size();
  return {out.narrow(1, 0, n), torch::softplus(out.narrow(1, n, n)) + config.sigma_min};
}

Status ExportSafetensors(const torch::nn::Module& module, const std::string& path,
                         const std::map<std::string, std::string>& metadata) {
  std::vector<torch::Tensor> keep;
  std::vector<TensorToWrite> tensors;
  auto add = [&](const std::string& name, const torch::Tensor& t) {
    torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat32).contiguous();
    keep.push_back(c);
    tensors.push_back({name, std::vector<int64_t>(c.sizes().begin(), c.sizes().end()), c.data_ptr<float>()});
  };
  for (const auto& p : module.named_parameters(true)) add(p.key(), p.value());
  for (const auto& b : module.named_buffers(true)) {
    if (b.key().find("num_batches_tracked") != std::string::npos) continue;
    add(b.key(), b.value());
  }
  return WriteSafetensors(path, tensors, metadata);
}

Status ImportSafetensors(torch::nn::Module& module, const SafetensorsFile& file) {
  torch::NoGradGuard ng;
  auto copy = [&](const std::string& name, torch::Tensor& t) -> Status {
    std::vector<int64_t> shape(t.sizes().begin(), t.sizes().end());
    torch::Tensor host = torch::empty(t.sizes(), torch::kFloat32);
    PRISM_RETURN_IF_ERROR(file.ReadF32(name, shape, host.data_ptr<float>()));
    t.copy_(host);
    return Status::Ok();
  };
  for (auto& p : module.named_parameters(true)) PRISM_RETURN_IF_ERROR(copy(p.key(), p.value()));
  for (auto& b : module.named_buffers(true)) {
    if (b.key().find("num_batches_tracked") != std::string::npos) continue;
    PRISM_RETURN_IF_ERROR(copy(b.key(), b.value()));
  }
  return Status::Ok();
}

void RecalibrateBatchNorm(torch::nn::Module& module, int batches, const std::function<void(int)>& forward) {
  std::vector<std::pair<torch::nn::BatchNormImplBase<1, torch::nn::BatchNorm1dImpl>*, c10::optional<double>>> bn1;
  std::vector<std::pair<torch::nn::BatchNormImplBase<2, torch::nn::BatchNorm2dImpl>*, c10::optional<double>>> bn2;
  for (const auto& m : module.modules(true)) {
    if (auto* b = m->as<torch::nn::BatchNorm1d>()) bn1.push_back({b, b->options.momentum()});
    if (auto* b = m->as<torch::nn::BatchNorm2d>()) bn2.push_back({b, b->options.momentum()});
  }
  for (auto& [b, _] : bn1) { b->reset_running_stats(); b->options.momentum(c10::nullopt); }
  for (auto& [b, _] : bn2) { b->reset_running_stats(); b->options.momentum(c10::nullopt); }
  module.train();
  {
    torch::NoGradGuard ng;
    for (int i = 0; i < batches; ++i) forward(i);
  }
  for (auto& [b, m] : bn1) b->options.momentum(m);
  for (auto& [b, m] : bn2) b->options.momentum(m);
  module.eval();
}

}  // namespace prism::train
