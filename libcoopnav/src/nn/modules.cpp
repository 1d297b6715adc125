#include "nn/eigen_config.hpp"  // first: configures Eigen

#include "coopnav/nn/modules.hpp"

#include <cmath>
#include <cstdint>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/ops.hpp"
#include "nn/kernels.hpp"

namespace coopnav::nn {

std::vector<NamedParameter> Module::NamedParameters() {
  std::vector<NamedParameter> out;
  CollectParameters("", &out);
  return out;
}

std::vector<NamedConstParameter> Module::NamedParameters() const {
  // CollectParameters only takes addresses; the pointers handed out here are const.
  std::vector<NamedParameter> all;
  const_cast<Module*>(this)->CollectParameters("", &all);
  std::vector<NamedConstParameter> out;
  out.reserve(all.size());
  for (auto& p : all) out.push_back({std::move(p.name), p.parameter});
  return out;
}

std::vector<Parameter*> Module::Parameters() {
  std::vector<Parameter*> out;
  for (const auto& p : NamedParameters()) out.push_back(p.parameter);
  return out;
}

void Module::ZeroGrad() {
  for (Parameter* p : Parameters()) p->grad.setZero(p->value.rows(), p->value.cols());
}

Index Module::NumScalars() const {
  Index n = 0;
  for (const auto& p : NamedParameters()) n += p.parameter->value.size();
  return n;
}

void InitUniform(float bound, Rng& rng, Parameter* p) {
  for (Index i = 0; i < p->value.size(); ++i) {
    p->value.data()[i] = static_cast<float>(rng.Uniform(-bound, bound));
  }
  p->MarkChanged();
}

// ---- Linear ------------------------------------------------------------------------------------

Linear::Linear(Index in_features, Index out_features, Rng& rng)
    : weight_(out_features, in_features, {out_features, in_features}), bias_(1, out_features, {out_features}) {
  COOPNAV_THROW_UNLESS(in_features > 0 && out_features > 0,
                       "nn::Linear: sizes must be positive, got " << in_features << " -> " << out_features);
  // torch.nn.Linear.reset_parameters: kaiming_uniform_(a = sqrt(5)) gives U(-1/sqrt(in), 1/sqrt(in))
  // for the weight, and the bias uses the same bound.
  const float bound = 1.0f / std::sqrt(static_cast<float>(in_features));
  InitUniform(bound, rng, &weight_);
  InitUniform(bound, rng, &bias_);
}

Var Linear::Forward(Tape& tape, Var x, ParamUse use) {
  if (use == ParamUse::kFrozen) return Affine(x, tape.Frozen(&weight_), tape.Frozen(&bias_));
  return Affine(x, tape.Param(&weight_), tape.Param(&bias_));
}

void Linear::Infer(const Matrix& x, Matrix* y) const {
  COOPNAV_THROW_UNLESS(x.cols() == in_features(),
                       "nn::Linear: input has " << x.cols() << " features, expected " << in_features());
  detail::AffineForward(x, weight_.value, bias_.value, y);
}

void Linear::CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) {
  out->push_back({prefix + "weight", &weight_});
  out->push_back({prefix + "bias", &bias_});
}

// ---- Mlp ---------------------------------------------------------------------------------------

Mlp::Mlp(const std::vector<Index>& sizes, Rng& rng) {
  COOPNAV_THROW_UNLESS(sizes.size() >= 2, "nn::Mlp: needs at least an input and an output size, got "
                                              << sizes.size() << " sizes");
  for (std::size_t i = 0; i + 1 < sizes.size(); ++i) layers_.emplace_back(sizes[i], sizes[i + 1], rng);
}

Var Mlp::Forward(Tape& tape, Var x, ParamUse use) {
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i].Forward(tape, x, use);
    if (i + 1 < layers_.size()) x = Relu(x);
  }
  return x;
}

const Matrix& Mlp::Infer(const Matrix& x, MlpWorkspace* ws) const {
  ws->layers.resize(layers_.size());
  const Matrix* in = &x;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    layers_[i].Infer(*in, &ws->layers[i]);
    if (i + 1 < layers_.size()) detail::ReluInPlace(&ws->layers[i]);
    in = &ws->layers[i];
  }
  return *in;
}

void Mlp::CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) {
  // nn.Sequential numbers its children, ReLUs included: the Linear layers are 0, 2, 4, ...
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    layers_[i].CollectParameters(prefix + std::to_string(2 * i) + ".", out);
  }
}

// ---- Lstm --------------------------------------------------------------------------------------

namespace {

// The copy `kept` holds of `weight` (`floats` floats at a 64-byte boundary), refilled by `pack`
// first unless it was made from this version of the weight for these kernels at this offset.
// The version names the contents (Parameter::version), so a copy made from an equal weight
// (another actor copied from this one) serves too; a copied workspace's buffer may start at
// another offset, and another kernel table may read another layout.
template <typename Pack>
const float* KeptCopy(const Parameter& weight, Index floats, Pack&& pack, KeptWeightCopy* kept) {
  const Index size = floats + 16;  // + 16: room to start at a 64-byte boundary
  if (kept->storage.size() != size) {
    kept->storage.resize(1, size);
    kept->version = 0;  // a new buffer holds nothing yet
  }
  const auto address = reinterpret_cast<std::uintptr_t>(kept->storage.data());
  const Index offset = static_cast<Index>((64 - address % 64) % 64 / sizeof(float));
  float* copy = kept->storage.data() + offset;
  const void* kernels = &detail::Kernels();
  if (kept->version != weight.version || kept->kernels != kernels || kept->offset != offset) {
    pack(copy);
    kept->version = weight.version;
    kept->kernels = kernels;
    kept->offset = offset;
  }
  return copy;
}

}  // namespace

Lstm::Lstm(Index in_features, Index hidden, Rng& rng)
    : weight_ih_(4 * hidden, in_features, {4 * hidden, in_features}),
      weight_hh_(4 * hidden, hidden, {4 * hidden, hidden}),
      bias_ih_(1, 4 * hidden, {4 * hidden}),
      bias_hh_(1, 4 * hidden, {4 * hidden}) {
  COOPNAV_THROW_UNLESS(in_features > 0 && hidden > 0,
                       "nn::Lstm: sizes must be positive, got in " << in_features << ", hidden " << hidden);
  // torch.nn.LSTM.reset_parameters: every tensor U(-1/sqrt(H), 1/sqrt(H)).
  const float bound = 1.0f / std::sqrt(static_cast<float>(hidden));
  for (Parameter* p : {&weight_ih_, &weight_hh_, &bias_ih_, &bias_hh_}) InitUniform(bound, rng, p);
}

Var Lstm::Forward(Tape& tape, Var x, Index steps) {
  return LstmLastHidden(x, tape.Param(&weight_ih_), tape.Param(&weight_hh_), tape.Param(&bias_ih_),
                        tape.Param(&bias_hh_), steps);
}

const Matrix& Lstm::Infer(const Matrix& x, Index steps, LstmWorkspace* ws) const {
  COOPNAV_THROW_UNLESS(steps > 0 && x.rows() > 0 && x.rows() % steps == 0 && x.cols() == weight_ih_.value.cols(),
                       "nn::Lstm: input " << x.rows() << "x" << x.cols() << " is not a batch of " << steps
                                          << "-step sequences of " << weight_ih_.value.cols() << " features");
  static_assert(sizeof(ws->buffers) / sizeof(ws->buffers[0]) == detail::kLstmBufferCount, "LstmWorkspace size");
  detail::LstmBuffers buffers = detail::LstmBuffersOf(ws->buffers);
  // Batch 1 (acting) on kernels that have them: W_ih and W_hh in the layouts their products read
  // best, kept between calls. Each step reads all of W_hh from the L2 cache (256 KB at H = 128),
  // from the packed copy as one aligned stream; packing costs about one step, so even refilled
  // on every call (the weights changing between calls) it pays from three steps on.
  const detail::KernelTable& kernels = detail::Kernels();
  const bool batch_one = x.rows() == steps && steps >= 3;
  const float* packed_w_ih = nullptr;
  const float* packed_w_hh = nullptr;
  if (batch_one && kernels.pack_t && steps <= 16) {  // <= 16 rows: the product gemm_rows_packed_t replaces
    packed_w_ih = KeptCopy(weight_ih_, kernels.packed_t_floats(weight_ih_.value.rows(), weight_ih_.value.cols()),
                           [&](float* out) {
                             kernels.pack_t(weight_ih_.value.rows(), weight_ih_.value.cols(), weight_ih_.value.data(),
                                            weight_ih_.value.outerStride(), out);
                           },
                           &ws->packed_w_ih);
  }
  if (batch_one && kernels.pack_nt) {
    const Index n = weight_hh_.value.rows(), k = weight_hh_.value.cols();
    packed_w_hh = KeptCopy(weight_hh_, kernels.packed_floats(n, k),
                           [&](float* out) {
                             kernels.pack_nt(n, k, weight_hh_.value.data(), weight_hh_.value.outerStride(),
                                             detail::LstmPackedGatePanels(k), out);
                           },
                           &ws->packed_w_hh);
  }
  detail::LstmForward(x, steps, weight_ih_.value, weight_hh_.value, bias_ih_.value, bias_hh_.value, &buffers,
                      &ws->h_last, packed_w_ih, packed_w_hh);
  return ws->h_last;
}

void Lstm::CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) {
  out->push_back({prefix + "weight_ih_l0", &weight_ih_});
  out->push_back({prefix + "weight_hh_l0", &weight_hh_});
  out->push_back({prefix + "bias_ih_l0", &bias_ih_});
  out->push_back({prefix + "bias_hh_l0", &bias_hh_});
}

}  // namespace coopnav::nn
