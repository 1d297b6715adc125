// The nn hot paths (every GEMM of the layers and the fused LSTM, and the LSTM's gate code),
// compiled once per instruction set and picked at start-up (nn/isa.cpp, docs/performance.md):
//   isa_kernels_v3.cpp  the portable kernels, compiled with the library's flags (-march=x86-64-v3
//                       by default); the only ones in a build without dispatch
//   isa_kernels_v4.cpp  the same source (nn/isa_kernels_impl.hpp) compiled with
//                       -march=x86-64-v4 (AVX-512), run only when the CPU reports AVX-512
//
// This header is the whole boundary between the two: plain C++ types and raw float pointers, no
// Eigen. The AVX-512 translation unit sees Eigen under another namespace name, so none of its
// instantiations (GEMM kernels, aligned allocators, packet maths) can be merged by the linker
// with the portable ones, nothing Eigen-typed crosses the boundary, and Eigen's heap alignment
// (EIGEN_MAX_ALIGN_BYTES, part of the public interface) stays the portable build's value.
//
// All matrices are row-major; `ld*` is the distance between consecutive rows, in floats.
#pragma once

#include <cstddef>

namespace coopnav::nn::detail {

using KernelIndex = std::ptrdiff_t;  // = Eigen::Index

// Which operand of a GEMM is transposed: C = A B, A B^T or A^T B.
enum class GemmOp { kNN, kNT, kTN };

// The gate code of one LSTM time step t for every sample b of a batch-major sequence (row
// b*steps + t): nn/lstm_kernel.cpp runs the GEMMs around it.
struct LstmStepForward {
  KernelIndex batch, steps, t, hidden;
  float* gates;            // (B*K x 4H) pre-activations of step t (input part) -> activated i, f, g, o
  const float* recurrent;  // (B x 4H) h_{t-1} W_hh^T, added to the pre-activations; null at t = 0
  float* cells;            // (B*K x H) c_t written (c_{t-1} read from row - 1 when t > 0)
  float* tanh_cells;       // (B*K x H) tanh(c_t) written
  float* h_next;           // h_t of sample b is written to h_next + b * h_next_stride
  KernelIndex h_next_stride;
};

struct LstmStepBackward {
  KernelIndex batch, steps, t, hidden;
  const float* gates;       // (B*K x 4H) activated gates of the forward pass
  const float* cells;       // (B*K x H) c_t (c_{t-1} read from row - 1 when t > 0)
  const float* tanh_cells;  // (B*K x H)
  const float* d_hidden;    // (B x H) d loss / d h_t
  float* d_cell;            // (B x H) d loss / d c_t in, d loss / d c_{t-1} out
  float* d_gates;           // (B*K x 4H) gradients of the pre-activations of step t written
};

struct KernelTable {
  const char* isa;  // "x86-64-v3", "x86-64-v4" or "native" (COOPNAV_NATIVE builds)
  // C (m x n) = op(A) op(B), or C += op(A) op(B) when `accumulate`; k is the inner dimension.
  void (*gemm)(GemmOp op, KernelIndex m, KernelIndex n, KernelIndex k, const float* a, KernelIndex lda,
               const float* b, KernelIndex ldb, float* c, KernelIndex ldc, bool accumulate);
  void (*lstm_step_forward)(const LstmStepForward& step);
  void (*lstm_step_backward)(const LstmStepBackward& step);
  // The batch-1 recurrence on a copy of the weight laid out in the order the product reads it
  // (null in a copy without one; then `gemm` serves). packed_floats(n, k) floats at a 64-byte
  // aligned address; pack_nt fills them from B (n x k, row-major), with gate_panels 0 for
  // gemm_1xnt_packed, which computes c (1 x n) = a (1 x k) B^T with exactly the operations `gemm`
  // does for that product, or LstmPackedGatePanels(H) for lstm_step_forward_packed.
  KernelIndex (*packed_floats)(KernelIndex n, KernelIndex k);
  void (*pack_nt)(KernelIndex n, KernelIndex k, const float* b, KernelIndex ldb, KernelIndex gate_panels, float* packed);
  void (*gemm_1xnt_packed)(KernelIndex n, KernelIndex k, const float* a, const float* packed, float* c);
  // A step t > 0 of batch 1 on that copy: step.recurrent (a 4H scratch, written) =
  // h_prev (1 x H) W_hh^T by gemm_1xnt_packed's operations, then lstm_step_forward's gate code,
  // block by block (the same numbers as the two calls in turn).
  void (*lstm_step_forward_packed)(const LstmStepForward& step, const float* h_prev, const float* packed_w_hh);
  // The batch-1 input projection on a copy of B in transposed panels (null without one):
  // packed_t_floats(n, k) floats at a 64-byte aligned address, filled by pack_t from B (n x k);
  // gemm_rows_packed_t computes C (m x n) = A (m x k) B^T for m <= 16 with the numbers of
  // `gemm` (kNT, not accumulating) for that product.
  KernelIndex (*packed_t_floats)(KernelIndex n, KernelIndex k);
  void (*pack_t)(KernelIndex n, KernelIndex k, const float* b, KernelIndex ldb, float* packed);
  void (*gemm_rows_packed_t)(KernelIndex m, KernelIndex n, KernelIndex k, const float* a, KernelIndex lda,
                             const float* packed, float* c, KernelIndex ldc);
};

// How lstm_step_forward_packed wants W_hh (4H x H) packed: H / 16 panels of 16 rows per gate
// side by side when H is a multiple of 16, else in plain order (0).
inline KernelIndex LstmPackedGatePanels(KernelIndex hidden) { return hidden % 16 == 0 ? hidden / 16 : 0; }

// The portable kernels: always built, run on any CPU the library was compiled for.
const KernelTable& PortableKernels();
// The AVX-512 kernels, or null when this build has none (no dispatch, another architecture).
// Calling them on a CPU without AVX-512 faults: Avx512Available() says whether that is safe.
const KernelTable* Avx512Kernels();

}  // namespace coopnav::nn::detail
