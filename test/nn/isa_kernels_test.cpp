// The dispatched kernels (nn/isa_kernels.hpp) against each other and against Eigen:
//   - the portable copy is exactly Eigen's blocked product (the bit-for-bit equality with the
//     builds before dispatch is checked across builds: bench/behaviour_identity.sh);
//   - the AVX-512 copy agrees with it up to float rounding (other summation orders in the GEMM,
//     Eigen's own AVX-512 exp), exactly where the order of operations is the same (products of
//     depth 1, the LSTM's backward gate code), and its kernels give the same bits wherever their
//     buffers start (so a run cannot depend on malloc or on the thread count);
//   - a whole actor step (forward, backward) and inference agree on both.
// The AVX-512 cases are skipped, with a warning, where the build or the CPU has no AVX-512.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

#include "coopnav/core/rng.hpp"
#include "coopnav/nn/moe_actor.hpp"
#include "coopnav/nn/ops.hpp"
#include "coopnav/nn/optim.hpp"
#include "coopnav/nn/safetensors.hpp"
#include "nn/gradcheck.hpp"  // libcoopnav/src/nn
#include "nn/isa.hpp"

using namespace coopnav::nn;
using coopnav::Rng;
using coopnav::nn::test::RandomMatrix;
using detail::GemmOp;
using detail::KernelTable;

namespace {

bool HaveAvx512() {
  if (detail::Avx512Available()) return true;
  WARN("no AVX-512 kernels in this build or on this CPU: only the portable kernels are checked");
  return false;
}

struct GemmCase {
  Index m, n, k;
};

// The operands of op(A) op(B) for an (m x n) result, each embedded in a wider matrix so that the
// row strides differ from the widths.
struct GemmOperands {
  Matrix a, b, c0;  // storage
  Index a_rows, a_cols, b_rows, b_cols;
};

GemmOperands MakeOperands(Rng& rng, GemmOp op, const GemmCase& g) {
  GemmOperands o;
  o.a_rows = op == GemmOp::kTN ? g.k : g.m;
  o.a_cols = op == GemmOp::kTN ? g.m : g.k;
  o.b_rows = op == GemmOp::kNT ? g.n : g.k;
  o.b_cols = op == GemmOp::kNT ? g.k : g.n;
  o.a = RandomMatrix(rng, o.a_rows, o.a_cols + 3);
  o.b = RandomMatrix(rng, o.b_rows, o.b_cols + 5);
  o.c0 = RandomMatrix(rng, g.m, g.n + 2);
  return o;
}

// C (m x n, inside a wider matrix) after gemm on `table`.
Matrix RunGemm(const KernelTable& table, GemmOp op, const GemmCase& g, const GemmOperands& o, bool accumulate) {
  Matrix c = o.c0;
  table.gemm(op, g.m, g.n, g.k, o.a.data(), o.a.cols(), o.b.data(), o.b.cols(), c.data(), c.cols(), accumulate);
  return c.leftCols(g.n);
}

// The same product as a plain Eigen expression in this translation unit (the ordinary Eigen,
// the library's flags): what the layers computed before the kernel table.
Matrix EigenGemm(GemmOp op, const GemmCase& g, const GemmOperands& o, bool accumulate) {
  Matrix c = o.c0.leftCols(g.n);
  const auto a = o.a.leftCols(o.a_cols);
  const auto b = o.b.leftCols(o.b_cols);
  switch (op) {
    case GemmOp::kNN:
      if (accumulate) c.noalias() += a * b; else c.noalias() = a * b;
      break;
    case GemmOp::kNT:
      if (accumulate) c.noalias() += a * b.transpose(); else c.noalias() = a * b.transpose();
      break;
    case GemmOp::kTN:
      if (accumulate) c.noalias() += a.transpose() * b; else c.noalias() = a.transpose() * b;
      break;
  }
  return c;
}

// |op(A)| |op(B)| (+ |C0|): the scale of each element's rounding error, in double.
Eigen::MatrixXd ErrorScale(GemmOp op, const GemmCase& g, const GemmOperands& o, bool accumulate) {
  const Eigen::MatrixXd a = o.a.leftCols(o.a_cols).cast<double>().cwiseAbs();
  const Eigen::MatrixXd b = o.b.leftCols(o.b_cols).cast<double>().cwiseAbs();
  Eigen::MatrixXd s = op == GemmOp::kNN ? Eigen::MatrixXd(a * b)
                      : op == GemmOp::kNT ? Eigen::MatrixXd(a * b.transpose())
                                          : Eigen::MatrixXd(a.transpose() * b);
  if (accumulate) s += o.c0.leftCols(g.n).cast<double>().cwiseAbs();
  return s;
}

// Products of up to 16 rows times a transposed weight run on the AVX-512 copy's own kernel
// (nn/isa_small_gemm_avx512.hpp): full and partial blocks of 4 and 16, and k tails.
const std::vector<GemmCase> kGemmCases = {{1, 1, 1},     {3, 5, 7},      {1, 512, 128}, {17, 33, 65},   {128, 512, 128},
                                          {96, 64, 33},  {40, 24, 700},  {5, 300, 2},   {16, 512, 128}, {1, 17, 33},
                                          {7, 5, 130},   {13, 4, 1},     {2, 3, 16},    {64, 4, 1}};

const char* OpName(GemmOp op) { return op == GemmOp::kNN ? "NN" : op == GemmOp::kNT ? "NT" : "TN"; }

// The kernel tables of this CPU: the portable one, and the AVX-512 one where it runs.
std::vector<const KernelTable*> TablesHere() {
  std::vector<const KernelTable*> tables = {&detail::PortableKernels()};
  if (detail::Avx512Available()) tables.push_back(detail::Avx512Kernels());
  return tables;
}

// Runs the library on `table` for the guard's life (also when a REQUIRE leaves the test early).
class KernelsForTest {
 public:
  explicit KernelsForTest(const KernelTable* table) : previous_(detail::SetKernelsForTesting(table)) {}
  ~KernelsForTest() { detail::SetKernelsForTesting(previous_); }
  KernelsForTest(const KernelsForTest&) = delete;
  KernelsForTest& operator=(const KernelsForTest&) = delete;

 private:
  const KernelTable* previous_;
};

// `floats` floats at a 64-byte boundary inside *buffer (the alignment the packed kernels read).
float* Aligned64(std::vector<float>* buffer, Index floats) {
  buffer->assign(static_cast<std::size_t>(floats) + 16, 0.0f);
  float* p = buffer->data();
  while (reinterpret_cast<std::uintptr_t>(p) % 64 != 0) ++p;
  return p;
}

}  // namespace

TEST_CASE("The portable GEMM kernel is exactly Eigen's blocked product", "[nn][isa]") {
  Rng rng(61);
  for (const GemmOp op : {GemmOp::kNN, GemmOp::kNT, GemmOp::kTN}) {
    for (const GemmCase& g : kGemmCases) {
      // Below Eigen's threshold (m + n + k < 20) a product is a coefficient loop whose scalar
      // multiply-adds the compiler may or may not fuse, translation unit by translation unit;
      // above it, Eigen's kernels spell every FMA out, so any two copies agree.
      if (g.m + g.n + g.k < 20) continue;
      const GemmOperands o = MakeOperands(rng, op, g);
      for (const bool acc : {false, true}) {
        INFO(OpName(op) << " m " << g.m << " n " << g.n << " k " << g.k << " accumulate " << acc);
        const Matrix got = RunGemm(detail::PortableKernels(), op, g, o, acc);
        const Matrix expected = EigenGemm(op, g, o, acc);
        CHECK(std::memcmp(got.data(), expected.data(), sizeof(float) * static_cast<std::size_t>(got.size())) == 0);
      }
    }
  }
}

TEST_CASE("The AVX-512 GEMM kernel equals the portable one up to float rounding", "[nn][isa]") {
  if (!HaveAvx512()) return;
  Rng rng(62);
  const KernelTable& v4 = *detail::Avx512Kernels();
  for (const GemmOp op : {GemmOp::kNN, GemmOp::kNT, GemmOp::kTN}) {
    for (const GemmCase& g : kGemmCases) {
      const GemmOperands o = MakeOperands(rng, op, g);
      for (const bool acc : {false, true}) {
        INFO(OpName(op) << " m " << g.m << " n " << g.n << " k " << g.k << " accumulate " << acc);
        const Matrix a = RunGemm(detail::PortableKernels(), op, g, o, acc);
        const Matrix b = RunGemm(v4, op, g, o, acc);
        const Eigen::MatrixXd scale = ErrorScale(op, g, o, acc);
        // Each result is within k+1 roundings of the exact sum (float epsilon 2^-24 each).
        const double eps = std::ldexp(1.0, -24) * static_cast<double>(g.k + 1);
        double worst = 0.0;
        for (Index i = 0; i < a.rows(); ++i)
          for (Index j = 0; j < a.cols(); ++j)
            worst = std::max(worst, std::abs(static_cast<double>(a(i, j)) - b(i, j)) / (2.0 * eps * scale(i, j) + 1e-30));
        CHECK(worst <= 1.0);
        // The same bits wherever the operands and the result start.
        for (const Index shift : {1, 5, 8, 13}) {
          GemmOperands moved;
          moved.a_rows = o.a_rows, moved.a_cols = o.a_cols, moved.b_rows = o.b_rows, moved.b_cols = o.b_cols;
          moved.a = Matrix::Zero(o.a.rows(), o.a.cols() + shift);
          moved.b = Matrix::Zero(o.b.rows(), o.b.cols() + shift);
          moved.c0 = Matrix::Zero(o.c0.rows(), o.c0.cols() + shift);
          moved.a.rightCols(o.a.cols()) = o.a;
          moved.b.rightCols(o.b.cols()) = o.b;
          moved.c0.rightCols(o.c0.cols()) = o.c0;
          Matrix c = moved.c0;
          v4.gemm(op, g.m, g.n, g.k, moved.a.data() + shift, moved.a.cols(), moved.b.data() + shift, moved.b.cols(),
                  c.data() + shift, c.cols(), acc);
          const Matrix got = c.middleCols(shift, g.n);
          INFO("operands shifted by " << shift << " floats");
          CHECK(std::memcmp(got.data(), b.data(), sizeof(float) * static_cast<std::size_t>(b.size())) == 0);
        }
        // One product per element: one rounding on either side.
        if (g.k == 1) CHECK(std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0);
      }
    }
  }
}

namespace {

struct StepBuffers {
  Index batch, steps, hidden;
  std::vector<float> gates, recurrent, cells, tanh_cells, h_next, d_hidden, d_cell, d_gates;
};

// Random forward inputs of step t (gates pre-activations, recurrent part, c_{t-1}) and backward
// inputs (activated gates, cells, dh, dc), in vectors with `pad` floats in front of each, so the
// data starts at any alignment.
StepBuffers RandomStep(Rng& rng, Index batch, Index steps, Index hidden) {
  StepBuffers s{batch, steps, hidden, {}, {}, {}, {}, {}, {}, {}, {}};
  auto fill = [&](std::vector<float>* v, Index n, double lo, double hi) {
    v->resize(static_cast<std::size_t>(n));
    for (float& x : *v) x = static_cast<float>(rng.Uniform(lo, hi));
  };
  const Index rows = batch * steps;
  fill(&s.gates, rows * 4 * hidden, -6.0, 6.0);
  fill(&s.recurrent, batch * 4 * hidden, -2.0, 2.0);
  fill(&s.cells, rows * hidden, -3.0, 3.0);
  fill(&s.tanh_cells, rows * hidden, -1.0, 1.0);
  fill(&s.h_next, batch * hidden, 0.0, 0.0);
  fill(&s.d_hidden, batch * hidden, -1.0, 1.0);
  fill(&s.d_cell, batch * hidden, -1.0, 1.0);
  fill(&s.d_gates, rows * 4 * hidden, 0.0, 0.0);
  return s;
}

// Forward of step t on `table` (backward = false), or backward from the forward values in `in`
// (backward = true), with every buffer copied to start `pad` floats into a fresh vector. Returns
// what the step wrote: (gates, cells, tanh_cells, h) or (d_cell, d_gates), concatenated.
std::vector<float> RunStep(const KernelTable& table, const StepBuffers& in, Index t, bool backward, std::size_t pad) {
  auto padded = [pad](const std::vector<float>& v) {
    std::vector<float> p(pad, 0.0f);
    p.insert(p.end(), v.begin(), v.end());
    return p;
  };
  std::vector<float> gates = padded(in.gates), recurrent = padded(in.recurrent), cells = padded(in.cells),
                     tanh_cells = padded(in.tanh_cells), h = padded(in.h_next), dh = padded(in.d_hidden),
                     dc = padded(in.d_cell), dz = padded(in.d_gates);
  std::vector<const std::vector<float>*> written;
  if (!backward) {
    detail::LstmStepForward f{in.batch, in.steps, t, in.hidden, gates.data() + pad,
                              t > 0 ? recurrent.data() + pad : nullptr, cells.data() + pad,
                              tanh_cells.data() + pad, h.data() + pad, in.hidden};
    table.lstm_step_forward(f);
    written = {&gates, &cells, &tanh_cells, &h};
  } else {
    detail::LstmStepBackward b{in.batch, in.steps, t, in.hidden, gates.data() + pad, cells.data() + pad,
                               tanh_cells.data() + pad, dh.data() + pad, dc.data() + pad, dz.data() + pad};
    table.lstm_step_backward(b);
    written = {&dc, &dz};
  }
  std::vector<float> out;
  for (const std::vector<float>* v : written) out.insert(out.end(), v->begin() + static_cast<std::ptrdiff_t>(pad), v->end());
  return out;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

}  // namespace

TEST_CASE("The AVX-512 LSTM gate code equals the portable one, and its bits do not depend on alignment",
          "[nn][isa][lstm]") {
  if (!HaveAvx512()) return;
  const KernelTable& v4 = *detail::Avx512Kernels();
  Rng rng(63);
  struct Case {
    Index batch, steps, hidden;
  };
  for (const Case c : {Case{1, 1, 16}, Case{3, 4, 64}, Case{2, 3, 5}, Case{4, 2, 37}, Case{2, 16, 128}}) {
    StepBuffers in = RandomStep(rng, c.batch, c.steps, c.hidden);
    for (const Index t : {Index{0}, c.steps - 1}) {
      INFO("batch " << c.batch << " steps " << c.steps << " hidden " << c.hidden << " t " << t);
      // Forward: sigmoid and tanh through exp, whose AVX-512 packet version is Eigen's own (a
      // few results differ in the last bit).
      const std::vector<float> portable = RunStep(detail::PortableKernels(), in, t, false, 0);
      const std::vector<float> avx512 = RunStep(v4, in, t, false, 0);
      REQUIRE(portable.size() == avx512.size());
      float worst = 0.0f;
      for (std::size_t i = 0; i < portable.size(); ++i)
        worst = std::max(worst, std::abs(portable[i] - avx512[i]) / (1.0f + std::abs(portable[i])));
      CHECK(worst <= 1e-6f);
      // Backward from the same forward values: products and sums in the same order, so the
      // same bits.
      StepBuffers after = in;
      after.gates.assign(portable.begin(), portable.begin() + static_cast<std::ptrdiff_t>(in.gates.size()));
      const std::vector<float> back_portable = RunStep(detail::PortableKernels(), after, t, true, 0);
      const std::vector<float> back_avx512 = RunStep(v4, after, t, true, 0);
      CHECK(SameBits(back_portable, back_avx512));
      for (const std::size_t pad : {1, 3, 8, 15}) {
        INFO("buffers start " << pad << " floats further");
        CHECK(SameBits(RunStep(v4, in, t, false, pad), avx512));
        CHECK(SameBits(RunStep(v4, after, t, true, pad), back_avx512));
      }
    }
  }
}

TEST_CASE("A MoE actor step and its inference agree on the portable and AVX-512 kernels", "[nn][isa][actor]") {
  if (!HaveAvx512()) return;
  Rng rng(64);
  MoeActorConfig config;
  config.window = 6;
  config.hidden = 48;
  config.num_experts = 3;
  MoeActor actor(config, rng);
  const Index batch = 9;
  const Matrix window = RandomMatrix(rng, batch * config.window, config.obs_dim);
  const Matrix omega = RandomMatrix(rng, batch, config.omega_dim);
  const Matrix r = RandomMatrix(rng, batch, config.action_dim);

  struct Result {
    Matrix mu, log_sigma, gate, infer_mu;
    std::vector<Matrix> grads;
  };
  auto run = [&](const KernelTable& table) {
    const KernelsForTest use(&table);
    Result out;
    actor.ZeroGrad();
    Tape tape;
    const ActorOutput y = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
    tape.Backward(Sum(Mul(Tanh(y.mu), tape.Constant(r))) + Mean(y.log_sigma));
    out.mu = y.mu.value();
    out.log_sigma = y.log_sigma.value();
    out.gate = y.gate.value();
    for (Parameter* p : actor.Parameters()) out.grads.push_back(p->grad);
    ActorWorkspace ws;
    actor.Infer(window, omega, &ws);
    out.infer_mu = ws.mu;
    return out;
  };
  const Result a = run(detail::PortableKernels());
  const Result b = run(*detail::Avx512Kernels());
  CHECK(a.mu.isApprox(b.mu, 1e-5f));
  CHECK(a.log_sigma.isApprox(b.log_sigma, 1e-5f));
  CHECK(a.gate.isApprox(b.gate, 1e-5f));
  CHECK(a.infer_mu.isApprox(b.infer_mu, 1e-5f));
  CHECK(b.infer_mu.isApprox(b.mu, 1e-5f));
  REQUIRE(a.grads.size() == b.grads.size());
  for (std::size_t k = 0; k < a.grads.size(); ++k) {
    INFO("parameter " << k);
    CHECK(a.grads[k].isApprox(b.grads[k], 1e-4f));
  }
}

TEST_CASE("The packed batch-1 recurrence gives the bits of the AVX-512 GEMM it replaces", "[nn][isa][lstm]") {
  REQUIRE(detail::PortableKernels().pack_nt == nullptr);  // the portable path never packs
  if (!HaveAvx512()) return;
  const KernelTable& v4 = *detail::Avx512Kernels();
  REQUIRE(v4.pack_nt != nullptr);
  Rng rng(31);
  for (const GemmCase g : {GemmCase{1, 512, 128}, GemmCase{1, 1, 1}, GemmCase{1, 3, 17}, GemmCase{1, 16, 16},
                           GemmCase{1, 17, 33}, GemmCase{1, 100, 200}, GemmCase{1, 148, 37}}) {
    CAPTURE(g.n, g.k);
    const GemmOperands o = MakeOperands(rng, GemmOp::kNT, g);
    const Matrix expected = RunGemm(v4, GemmOp::kNT, g, o, false);
    std::vector<float> packed;
    float* p = Aligned64(&packed, v4.packed_floats(g.n, g.k));
    v4.pack_nt(g.n, g.k, o.b.data(), o.b.outerStride(), 0, p);
    Matrix got = o.c0;
    v4.gemm_1xnt_packed(g.n, g.k, o.a.data(), p, got.data());
    REQUIRE(std::memcmp(got.data(), expected.data(), sizeof(float) * static_cast<std::size_t>(g.n)) == 0);
  }
}

TEST_CASE("The batch-1 input projection on transposed panels gives the bits of the AVX-512 GEMM it replaces",
          "[nn][isa][lstm]") {
  REQUIRE(detail::PortableKernels().pack_t == nullptr);  // the portable path never packs
  if (!HaveAvx512()) return;
  const KernelTable& v4 = *detail::Avx512Kernels();
  REQUIRE(v4.pack_t != nullptr);
  Rng rng(34);
  for (const GemmCase g : {GemmCase{16, 512, 128}, GemmCase{16, 128, 33}, GemmCase{1, 1, 1}, GemmCase{3, 17, 5},
                           GemmCase{4, 16, 16}, GemmCase{5, 33, 31}, GemmCase{13, 100, 200}, GemmCase{16, 48, 47},
                           GemmCase{7, 64, 17}}) {
    CAPTURE(g.m, g.n, g.k);
    const GemmOperands o = MakeOperands(rng, GemmOp::kNT, g);
    const Matrix expected = RunGemm(v4, GemmOp::kNT, g, o, false);
    std::vector<float> packed;
    float* p = Aligned64(&packed, v4.packed_t_floats(g.n, g.k));
    v4.pack_t(g.n, g.k, o.b.data(), o.b.outerStride(), p);
    // The layout itself: panel j / 16, row kk, lane j % 16 holds B(j, kk).
    bool layout = true;
    for (Index j = 0; j < g.n; ++j) {
      for (Index kk = 0; kk < g.k; ++kk) layout = layout && p[((j / 16) * g.k + kk) * 16 + j % 16] == o.b(j, kk);
    }
    CHECK(layout);
    Matrix got = o.c0;
    v4.gemm_rows_packed_t(g.m, g.n, g.k, o.a.data(), o.a.outerStride(), p, got.data(), got.outerStride());
    const Matrix got_c = got.leftCols(g.n);
    REQUIRE(std::memcmp(got_c.data(), expected.data(), sizeof(float) * static_cast<std::size_t>(expected.size())) == 0);
    CHECK(got.rightCols(2) == o.c0.rightCols(2));  // nothing written past n
  }
}

// Lstm::Infer at batch 1 runs on the kept copies (the transposed-panel input projection, the
// fused product-and-gate step, or the plain packed product when H is not a multiple of 16); the
// tape's LstmLastHidden runs on the unpacked weights. The same numbers, bit for bit.
TEST_CASE("Batch-1 LSTM inference on the packed weights equals the tape's LSTM bit for bit", "[nn][isa][lstm]") {
  for (const KernelTable* table : TablesHere()) {
    const KernelsForTest use(table);
    Rng rng(35);
    for (const Index hidden : {24, 32, 128}) {
      for (const Index steps : {3, 6, 16, 17}) {
        CAPTURE(table->isa, hidden, steps);
        const Index in = hidden == 128 ? 128 : 13;
        Lstm lstm(in, hidden, rng);
        const Matrix x = RandomMatrix(rng, steps, in);
        Tape tape;
        const Var h = lstm.Forward(tape, tape.Constant(x), steps);
        LstmWorkspace ws;
        const Matrix& got = lstm.Infer(x, steps, &ws);
        CHECK((ws.packed_w_hh.version != 0) == (table->pack_nt != nullptr));
        CHECK((ws.packed_w_ih.version != 0) == (table->pack_t != nullptr && steps <= 16));
        REQUIRE(got.rows() == 1);
        CHECK(std::memcmp(got.data(), h.value().data(), sizeof(float) * static_cast<std::size_t>(hidden)) == 0);
      }
    }
  }
}

TEST_CASE("Every writer of a Parameter gives it a version no other contents had, copies keep it", "[nn][isa][lstm]") {
  Rng rng(33);
  Lstm lstm(5, 4, rng);
  const Lstm& read = lstm;
  const std::uint64_t v0 = read.weight_hh().version;
  CHECK(v0 != 0);
  Lstm copy = lstm;
  CHECK(static_cast<const Lstm&>(copy).weight_hh().version == v0);  // the same contents
  Lstm other(5, 4, rng);
  CHECK(static_cast<const Lstm&>(other).weight_hh().version != v0);

  std::vector<std::uint64_t> seen{v0, static_cast<const Lstm&>(other).weight_hh().version};
  auto check_new = [&](const char* writer) {
    INFO(writer);
    const std::uint64_t v = read.weight_hh().version;
    for (const std::uint64_t old : seen) CHECK(v != old);
    seen.push_back(v);
  };
  // Adam::Step
  for (Parameter* p : lstm.Parameters()) p->grad.setConstant(0.5f);
  Adam adam(lstm.NamedParameters(), AdamConfig{});
  adam.Step();
  check_new("Adam::Step");
  PolyakUpdate(other, 0.5f, &lstm);
  check_new("PolyakUpdate");
  AssignModuleTensors(ModuleTensors(other), "", "test", &lstm);
  check_new("AssignModuleTensors");
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "coopnav_isa_version_test.safetensors";
  SaveModule(file.string(), copy);
  LoadModule(file.string(), &lstm);
  std::filesystem::remove(file);
  check_new("LoadModule");
  Parameter plain(3, 2, {3, 2});
  const std::uint64_t before_init = plain.version;
  InitUniform(0.1f, rng, &plain);
  CHECK(plain.version != before_init);
  for (const std::uint64_t old : seen) CHECK(plain.version != old);
  lstm.weight_hh();  // mutable access
  check_new("Lstm::weight_hh()");
  Parameter& held = lstm.weight_hh();
  held.MarkChanged();
  check_new("MarkChanged");
  lstm = other;
  CHECK(read.weight_hh().version == static_cast<const Lstm&>(other).weight_hh().version);  // assignment
}

// Inference keeps a packed copy of W_hh in its workspace between calls (batch 1, AVX-512): it
// must follow every change of the weights (an optimiser step, Polyak averaging, a checkpoint
// load, an assignment, another actor on the same workspace, a copied workspace), and never serve
// the copy of an earlier call. Each case compares a reused workspace with a fresh one, bit for bit.
TEST_CASE("Batch-1 inference's kept copy of W_hh follows every writer of the weights", "[nn][isa][actor]") {
  for (const KernelTable* table : TablesHere()) {
    CAPTURE(table->isa);
    const KernelsForTest use(table);
    Rng rng(32);
    MoeActorConfig config;
    config.obs_dim = 9;
    config.window = 6;
    config.hidden = 24;
    MoeActor actor(config, rng);
    const MoeActor source(config, rng);  // other weights, for the writers that copy from one
    const Matrix window = RandomMatrix(rng, config.window, config.obs_dim);
    const Matrix omega = RandomMatrix(rng, 1, config.omega_dim);
    ActorWorkspace reused;
    auto fresh_mu = [&](const MoeActor& a) {
      ActorWorkspace ws;
      a.Infer(window, omega, &ws);
      return Matrix(ws.mu);
    };
    auto same_as_fresh = [&](const MoeActor& a, const char* writer) {
      INFO(writer);
      const Matrix before = reused.mu;
      a.Infer(window, omega, &reused);
      CHECK(reused.mu != before);  // the writer did change the output
      CHECK(std::memcmp(reused.mu.data(), fresh_mu(a).data(), sizeof(float) * reused.mu.size()) == 0);
    };
    actor.Infer(window, omega, &reused);
    const bool packs = table->pack_nt != nullptr;
    CHECK((reused.lstm.packed_w_hh.version != 0) == packs);
    CHECK((reused.lstm.packed_w_ih.version != 0) == packs);
    // A second call on the same weights reuses the copies.
    const std::uint64_t packed_ih = reused.lstm.packed_w_ih.version, packed_hh = reused.lstm.packed_w_hh.version;
    actor.Infer(window, omega, &reused);
    CHECK(reused.lstm.packed_w_ih.version == packed_ih);
    CHECK(reused.lstm.packed_w_hh.version == packed_hh);

    Tape tape;
    const ActorOutput y = actor.Forward(tape, tape.Constant(window), tape.Constant(omega));
    actor.ZeroGrad();
    tape.Backward(Sum(y.mu) + Sum(y.log_sigma));
    AdamConfig adam_config;
    adam_config.learning_rate = 0.05f;
    Adam adam(actor.NamedParameters(), adam_config);
    adam.Step();
    same_as_fresh(actor, "Adam::Step");
    PolyakUpdate(source, 0.5f, &actor);
    same_as_fresh(actor, "PolyakUpdate");
    MoeActor scaled = source;
    scaled.lstm().weight_hh().value *= 0.5f;  // through the mutable accessor
    AssignModuleTensors(ModuleTensors(scaled), "", "test", &actor);
    same_as_fresh(actor, "AssignModuleTensors");
    const std::filesystem::path file = std::filesystem::temp_directory_path() / "coopnav_isa_cache_test.safetensors";
    SaveModule(file.string(), source);
    LoadModule(file.string(), &actor);
    std::filesystem::remove(file);
    same_as_fresh(actor, "LoadModule");
    InitUniform(0.2f, rng, &actor.lstm().weight_hh());
    same_as_fresh(actor, "InitUniform");
    Parameter& held = actor.lstm().weight_hh();
    actor.Infer(window, omega, &reused);
    held.value.array() += 0.125f;  // a reference held across a call: MarkChanged after writing
    held.MarkChanged();
    same_as_fresh(actor, "MarkChanged");
    // Another actor (a copy with other recurrent weights) through the same workspace, and back.
    MoeActor other = actor;
    other.lstm().weight_hh().value.array() -= 0.25f;
    same_as_fresh(other, "another actor");
    same_as_fresh(actor, "the first actor again");
    actor = other;
    same_as_fresh(actor, "assignment");
    // A copied workspace: its buffer may start at another offset from a 64-byte boundary.
    for (int i = 0; i < 4; ++i) {
      std::vector<Matrix> shift(static_cast<std::size_t>(i), Matrix(1, 4));  // moves where malloc puts the copy
      ActorWorkspace copied = reused;
      actor.Infer(window, omega, &copied);
      CHECK(std::memcmp(copied.mu.data(), fresh_mu(actor).data(), sizeof(float) * copied.mu.size()) == 0);
    }
  }
}
