// The choice of the nn kernels (coopnav/nn/isa.hpp) and the hook the tests use to run either copy.
#pragma once

#include <string>

#include "nn/isa_kernels.hpp"

namespace coopnav::nn::detail {

// Whether this CPU and OS run x86-64-v4 code (AVX-512 F, BW, CD, DQ, VL with the ZMM state
// enabled by the OS, plus the x86-64-v3 set).
bool CpuSupportsX86_64_V4();

// The kernels that `env_value` (COOPNAV_ISA, null when unset) selects, given what the CPU
// supports and which kernels were built. Throws coopnav::Error naming COOPNAV_ISA and the value
// when it is unknown, or asks for kernels that cannot run.
const KernelTable& ResolveKernels(const char* env_value, bool cpu_has_v4, const KernelTable* avx512);

// The kernels of this process: resolved once from the environment on first use.
const KernelTable& Kernels();

// Whether Avx512Kernels() exist and may run on this CPU (tests compare them with the portable ones).
inline bool Avx512Available() { return Avx512Kernels() != nullptr && CpuSupportsX86_64_V4(); }

// Test hook: runs every later nn call on `table` until the returned previous table is restored
// (not thread-safe: for single-threaded tests only).
const KernelTable* SetKernelsForTesting(const KernelTable* table);

}  // namespace coopnav::nn::detail
