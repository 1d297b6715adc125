// Layers with a named, ordered parameter registry. Names and tensor layouts follow PyTorch's
// state_dict (Linear: "weight" [out, in], "bias" [out]; LSTM: "weight_ih_l0" [4H, in],
// "weight_hh_l0" [4H, H], "bias_ih_l0", "bias_hh_l0" [4H], gate order i, f, g, o), so a
// checkpoint loads into the equivalent torch.nn module by name. The order of the registry is the
// order of the code in CollectParameters: fixed, and relied on by Adam state and checkpoints.
//
// Modules are plain values: copying one (e.g. for a target network) copies its parameters.
// Initialisation follows PyTorch's defaults, drawn from an explicit Rng.
#pragma once

#include <string>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/tape.hpp"

namespace coopnav::nn {

struct NamedParameter {
  std::string name;
  Parameter* parameter;
};

struct NamedConstParameter {
  std::string name;
  const Parameter* parameter;
};

class Module {
 public:
  virtual ~Module() = default;

  // Appends this module's parameters, each name prefixed with `prefix` (e.g. "lstm.").
  virtual void CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) = 0;

  std::vector<NamedParameter> NamedParameters();
  std::vector<NamedConstParameter> NamedParameters() const;
  std::vector<Parameter*> Parameters();
  // Sets every Parameter::grad to zero.
  void ZeroGrad();
  // Total number of scalars in all parameters.
  Index NumScalars() const;

 protected:
  Module() = default;
  Module(const Module&) = default;
  Module& operator=(const Module&) = default;
};

// How a layer's parameters enter a tape: as trainable leaves (Backward forms their gradients),
// or frozen (Tape::Frozen: read in place, no gradient work; the input's gradient is the same).
enum class ParamUse { kTrain, kFrozen };

// Fills `p` with U(-bound, bound), row-major, from `rng` (PyTorch's default for Linear and LSTM
// uses bound = 1/sqrt(fan_in) and 1/sqrt(hidden)).
void InitUniform(float bound, Rng& rng, Parameter* p);

// y = x W^T + b: torch.nn.Linear(in, out).
class Linear : public Module {
 public:
  Linear() = default;
  Linear(Index in_features, Index out_features, Rng& rng);

  Var Forward(Tape& tape, Var x, ParamUse use = ParamUse::kTrain);
  // The same numbers without a tape; `y` is resized only if its shape changes.
  void Infer(const Matrix& x, Matrix* y) const;

  void CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) override;

  Index in_features() const { return weight_.value.cols(); }
  Index out_features() const { return weight_.value.rows(); }
  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }
  const Parameter& weight() const { return weight_; }
  const Parameter& bias() const { return bias_; }

 private:
  Parameter weight_;  // (out x in)
  Parameter bias_;    // (1 x out), checkpoint shape [out]
};

// Scratch for Mlp::Infer: one output buffer per layer.
struct MlpWorkspace {
  std::vector<Matrix> layers;
};

// Linear layers with ReLU between them (none after the last): torch.nn.Sequential(Linear, ReLU,
// Linear, ...), so the parameters are named "0.weight", "0.bias", "2.weight", ...
class Mlp : public Module {
 public:
  Mlp() = default;
  // sizes = {in, hidden..., out}, at least two entries.
  Mlp(const std::vector<Index>& sizes, Rng& rng);

  Var Forward(Tape& tape, Var x, ParamUse use = ParamUse::kTrain);
  // Returns a reference to the output inside `workspace`.
  const Matrix& Infer(const Matrix& x, MlpWorkspace* workspace) const;

  void CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) override;

  const std::vector<Linear>& layers() const { return layers_; }
  std::vector<Linear>& layers() { return layers_; }

 private:
  std::vector<Linear> layers_;
};

// Internal: a weight copied into the layout a kernel reads, 64-byte aligned, kept between calls;
// valid while the weight's Parameter::version, the kernel table and the start offset inside
// `storage` are the ones recorded here.
struct KeptWeightCopy {
  Matrix storage;
  std::uint64_t version = 0;  // 0: nothing kept
  const void* kernels = nullptr;
  Index offset = 0;  // floats from storage.data() to the aligned copy
};

// Scratch for Lstm::Infer.
struct LstmWorkspace {
  Matrix buffers[8];  // internal: the fused kernel's buffers
  Matrix h_last;  // (batch x H) the result
  // Internal: at batch 1 on kernels that have them (AVX-512), W_ih and W_hh in the layouts the
  // input projection and the recurrence read.
  KeptWeightCopy packed_w_ih, packed_w_hh;
};

// One-layer torch.nn.LSTM(in, hidden, batch_first=True) with zero initial state, returning the
// last hidden state. Input: (batch*steps x in), row b*steps + t is sample b at step t.
class Lstm : public Module {
 public:
  Lstm() = default;
  Lstm(Index in_features, Index hidden, Rng& rng);

  Var Forward(Tape& tape, Var x, Index steps);
  const Matrix& Infer(const Matrix& x, Index steps, LstmWorkspace* workspace) const;

  void CollectParameters(const std::string& prefix, std::vector<NamedParameter>* out) override;

  Index hidden() const { return weight_hh_.value.cols(); }
  // Mutable access counts as a change (Parameter::MarkChanged), so a write through the returned
  // reference before the next Infer is seen by Infer's kept copy of W_hh. A reference held
  // across an Infer call must be followed by MarkChanged after writing.
  Parameter& weight_ih() { return Changed(&weight_ih_); }
  Parameter& weight_hh() { return Changed(&weight_hh_); }
  Parameter& bias_ih() { return Changed(&bias_ih_); }
  Parameter& bias_hh() { return Changed(&bias_hh_); }
  const Parameter& weight_ih() const { return weight_ih_; }
  const Parameter& weight_hh() const { return weight_hh_; }
  const Parameter& bias_ih() const { return bias_ih_; }
  const Parameter& bias_hh() const { return bias_hh_; }

 private:
  static Parameter& Changed(Parameter* p) {
    p->MarkChanged();
    return *p;
  }

  Parameter weight_ih_;  // (4H x in)
  Parameter weight_hh_;  // (4H x H)
  Parameter bias_ih_;    // (1 x 4H)
  Parameter bias_hh_;    // (1 x 4H)
};

}  // namespace coopnav::nn
