// Reverse-mode automatic differentiation on whole float32 matrices (after Stan Math and the
// PyTorch C++ frontend). A Tape is a vector of nodes in creation order; every op computes its
// value at once and records what its backward step needs; Backward() walks the nodes in reverse.
// The tape is always passed explicitly: there is no global tape and no global state.
//
// Values are row-major (batch x features) matrices. Parameters live outside the tape (they
// outlive every step) and enter it as leaves; Backward() adds their gradients into
// Parameter::grad, which the optimiser reads and the caller zeroes.
//
// Steady state: Reset() keeps every node and its buffers, so a step that records the same ops
// with the same shapes as the previous one does not touch the heap.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace coopnav::nn {

// (rows x cols), row-major: rows are samples (or samples x time steps), columns are features.
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Index = Eigen::Index;

// A trainable tensor. `value` and `grad` have the same (rows x cols) shape; `shape` is the
// tensor's shape in checkpoints, as PyTorch names it (a bias is stored here as 1 x out and has
// shape [out]).
//
// `version` names the contents of `value`: a number taken from one process-wide counter, so no
// two different contents ever share one (a copy of a Parameter has its contents and so its
// version). Whoever writes `value` calls MarkChanged() afterwards (Adam::Step, PolyakUpdate,
// AssignModuleTensors, InitUniform and the learners' own writes do); copies derived from `value`
// and kept between calls (Lstm::Infer's batch-1 copy of W_hh) are refreshed when it moves.
struct Parameter {
  Parameter() = default;
  Parameter(Index rows, Index cols, std::vector<std::int64_t> torch_shape);

  void MarkChanged() { version = NewParameterVersion(); }

  Matrix value;
  Matrix grad;
  std::vector<std::int64_t> shape;
  std::uint64_t version = NewParameterVersion();

  // The next number of the process-wide counter (thread-safe; never 0).
  static std::uint64_t NewParameterVersion();
};

class Tape;

// A handle to one node of a tape: the tape and the node's index. Cheap to copy; valid until the
// tape is Reset().
class Var {
 public:
  Var() = default;

  bool valid() const { return tape_ != nullptr; }
  Tape& tape() const { return *tape_; }
  int index() const { return index_; }
  const Matrix& value() const;
  // The gradient of the last Backward() loss with respect to this node (leaves made with
  // Tape::Variable and every node that depends on one; a parameter's gradient is in
  // Parameter::grad).
  const Matrix& grad() const;
  Index rows() const { return value().rows(); }
  Index cols() const { return value().cols(); }

 private:
  friend class Tape;
  Var(Tape* tape, int index) : tape_(tape), index_(index) {}
  Tape* tape_ = nullptr;
  int index_ = -1;
};

namespace detail {

enum class OpCode : std::uint8_t {
  kConstant,
  kVariable,
  kParameter,
  kMatMul,
  kMatMulBT,
  kAffine,
  kAdd,
  kSub,
  kMul,
  kScaleShift,
  kConcat,
  kSlice,
  kSliceRows,
  kSum,
  kMean,
  kSumFeatures,
  kRelu,
  kTanh,
  kSigmoid,
  kExp,
  kLog,
  kSoftplus,
  kSquare,
  kClamp,
  kSoftmax,
  kMinimum,
  kGaussianSample,
  kLstm,
};

// One recorded op. Buffers (value, grad, aux) keep their capacity across Tape::Reset().
struct Node {
  OpCode op = OpCode::kConstant;
  bool requires_grad = false;
  std::vector<int> inputs;
  float f0 = 0.0f, f1 = 0.0f;  // scalar arguments (scale/shift, clamp bounds)
  Index i0 = 0, i1 = 0;        // integer arguments (slice range, LSTM steps)
  Matrix value;
  Matrix grad;
  const Matrix* external_value = nullptr;  // parameter leaves read the parameter in place
  Matrix* external_grad = nullptr;         // ... and accumulate into Parameter::grad
  Matrix aux[8];                           // what the op's backward step needs

  const Matrix& Value() const { return external_value ? *external_value : value; }
  Matrix& Grad() { return external_grad ? *external_grad : grad; }
};

struct OpRecorder;  // src/nn: the ops' implementation

}  // namespace detail

class Tape {
 public:
  Tape() = default;
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  // Forgets every node but keeps their storage for the next step.
  void Reset();
  int size() const { return size_; }

  // A leaf without gradient (observations, targets). The value is copied into the tape.
  Var Constant(const Matrix& value);
  // A constant (rows x cols) leaf of one value, written in place (no temporary matrix).
  Var Filled(Index rows, Index cols, float value);
  // A leaf whose gradient is kept on the tape (Var::grad), e.g. for gradient checks.
  Var Variable(const Matrix& value);
  // A parameter leaf: read in place, gradient added into parameter->grad by Backward().
  // The parameter must outlive the tape step.
  Var Param(Parameter* parameter);
  // A parameter read in place as a constant: no gradient is formed for it (a network that is
  // only differentiated through, like the critic inside the actor's loss). It must outlive the
  // step and not change during it; nothing is written to it, so threads may share it.
  Var Frozen(const Parameter* parameter);

  // Seeds d loss / d loss = 1 for a 1x1 `loss` and propagates to every node it depends on.
  // Node gradients are recomputed from zero; parameter gradients accumulate.
  void Backward(Var loss);

 private:
  friend class Var;
  friend struct detail::OpRecorder;
  detail::Node& NewNode(detail::OpCode op, Var* out);
  detail::Node& node(int i) { return *nodes_[static_cast<std::size_t>(i)]; }
  const detail::Node& node(int i) const { return *nodes_[static_cast<std::size_t>(i)]; }
  void BackwardNode(int i);

  // unique_ptr keeps node addresses stable while the vector grows, so a reference to one
  // node's value stays valid while the next node is recorded.
  std::vector<std::unique_ptr<detail::Node>> nodes_;
  int size_ = 0;
};

}  // namespace coopnav::nn
