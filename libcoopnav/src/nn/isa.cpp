#include "nn/isa.hpp"

#include <atomic>
#include <cstdlib>
#include <cstring>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/isa.hpp"

namespace coopnav::nn::detail {
namespace {

constexpr const char* kVariable = "COOPNAV_ISA";

std::atomic<const KernelTable*> g_override{nullptr};

}  // namespace

bool CpuSupportsX86_64_V4() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  // libgcc / compiler-rt read CPUID and XGETBV: a feature counts only when the OS saves its
  // registers. (The x86-64-v3 extras F16C, LZCNT and MOVBE come with every AVX-512 CPU; clang 14
  // has no names for them.)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
         __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

const KernelTable& ResolveKernels(const char* env_value, bool cpu_has_v4, const KernelTable* avx512) {
  const std::string value = env_value ? env_value : "";
  if (value.empty() || value == "auto") return avx512 && cpu_has_v4 ? *avx512 : PortableKernels();
  if (value == "x86-64-v3") return PortableKernels();
  if (value == "x86-64-v4") {
    COOPNAV_THROW_UNLESS(avx512, kVariable << "=x86-64-v4: this build of libcoopnav has no AVX-512 kernels "
                                           << "(configured with COOPNAV_DISPATCH=OFF or COOPNAV_NATIVE=ON, or not x86-64)");
    COOPNAV_THROW_UNLESS(cpu_has_v4, kVariable << "=x86-64-v4: this CPU does not report AVX-512 (F, BW, CD, DQ, VL); "
                                               << "use x86-64-v3 or auto");
    return *avx512;
  }
  COOPNAV_THROW(kVariable << "=\"" << value << "\": expected auto, x86-64-v3 or x86-64-v4");
}

const KernelTable& Kernels() {
  if (const KernelTable* t = g_override.load(std::memory_order_relaxed)) return *t;
  // Resolved once; a bad value throws here, and again on every later call (the static stays
  // uninitialised), so no nn call runs on a half-understood setting.
  static const KernelTable& chosen = ResolveKernels(std::getenv(kVariable), CpuSupportsX86_64_V4(), Avx512Kernels());
  return chosen;
}

const KernelTable* SetKernelsForTesting(const KernelTable* table) { return g_override.exchange(table); }

}  // namespace coopnav::nn::detail

namespace coopnav::nn {

std::string KernelIsa() { return detail::Kernels().isa; }

}  // namespace coopnav::nn
