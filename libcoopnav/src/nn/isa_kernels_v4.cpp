// The AVX-512 copy of the dispatched kernels (nn/isa_kernels.hpp). CMake compiles this file with
// -march=x86-64-v4 and COOPNAV_AVX512_KERNELS=1 when the build dispatches (COOPNAV_DISPATCH,
// libcoopnav/CMakeLists.txt); otherwise it only says that there are no such kernels.
//
// Eigen is included under another namespace name, so every Eigen function and template this file
// instantiates (GEMM, packing, packet maths, aligned allocation) is a symbol of its own, which
// the linker cannot merge with the portable copies: no AVX-512 instruction is reachable except
// through Avx512Kernels(). Only nn/isa_kernels.hpp (plain types) is shared with the rest.
// test/nn/isa_symbols_test.sh checks the object file for symbols outside that namespace.
#include "nn/isa_kernels.hpp"

#if defined(COOPNAV_AVX512_KERNELS) && COOPNAV_AVX512_KERNELS

#if !defined(__AVX512F__) || !defined(__AVX512BW__) || !defined(__AVX512DQ__) || !defined(__AVX512VL__)
#error "isa_kernels_v4.cpp must be compiled with -march=x86-64-v4"
#endif

#include "nn/eigen_config.hpp"  // the same GEMM stack limit as the portable copy

#define Eigen coopnav_eigen_avx512
#include <Eigen/Core>

#include "nn/isa_small_gemm_avx512.hpp"

#define COOPNAV_KERNEL_NS isa_v4
#define COOPNAV_KERNEL_CHUNK 16
#define COOPNAV_KERNEL_FEW_ROWS 1
#define COOPNAV_KERNEL_ISA_NAME "x86-64-v4"
#include "nn/isa_kernels_impl.hpp"

namespace coopnav::nn::detail {
const KernelTable* Avx512Kernels() { return &isa_v4::kTable; }
}  // namespace coopnav::nn::detail

#else

namespace coopnav::nn::detail {
const KernelTable* Avx512Kernels() { return nullptr; }
}  // namespace coopnav::nn::detail

#endif
