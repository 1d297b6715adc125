// The choice of the nn kernels (nn/isa.cpp): COOPNAV_ISA's values, its errors, and what the
// process runs on. ResolveKernels is given a stand-in for the AVX-512 table, so every branch
// runs on any CPU.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <string>

#include "coopnav/core/error.hpp"
#include "coopnav/nn/isa.hpp"
#include "nn/isa.hpp"  // libcoopnav/src/nn

using namespace coopnav::nn::detail;

namespace {
// A table that is never called: only its address and name are compared.
const KernelTable kStandIn = {"stand-in", nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
}  // namespace

TEST_CASE("COOPNAV_ISA unset or auto picks the AVX-512 kernels only when they exist and the CPU runs them",
          "[nn][isa]") {
  const KernelTable* portable = &PortableKernels();
  for (const char* value : {static_cast<const char*>(nullptr), "", "auto"}) {
    INFO("COOPNAV_ISA " << (value ? value : "(unset)"));
    CHECK(&ResolveKernels(value, true, &kStandIn) == &kStandIn);
    CHECK(&ResolveKernels(value, false, &kStandIn) == portable);
    CHECK(&ResolveKernels(value, true, nullptr) == portable);
    CHECK(&ResolveKernels(value, false, nullptr) == portable);
  }
}

TEST_CASE("COOPNAV_ISA=x86-64-v3 forces the portable kernels, x86-64-v4 the AVX-512 ones", "[nn][isa]") {
  CHECK(&ResolveKernels("x86-64-v3", true, &kStandIn) == &PortableKernels());
  CHECK(&ResolveKernels("x86-64-v3", false, nullptr) == &PortableKernels());
  CHECK(&ResolveKernels("x86-64-v4", true, &kStandIn) == &kStandIn);
}

TEST_CASE("COOPNAV_ISA with an unknown value, or asking for kernels that cannot run, throws naming it",
          "[nn][isa]") {
  using Catch::Contains;
  for (const char* value : {"avx512", "X86-64-V3", "x86-64-v3 ", "native"}) {
    INFO(value);
    REQUIRE_THROWS_AS(ResolveKernels(value, true, &kStandIn), coopnav::Error);
    REQUIRE_THROWS_WITH(ResolveKernels(value, true, &kStandIn),
                        Contains("COOPNAV_ISA") && Contains(std::string("\"") + value + "\"") &&
                            Contains("auto, x86-64-v3 or x86-64-v4"));
  }
  REQUIRE_THROWS_WITH(ResolveKernels("x86-64-v4", false, &kStandIn),
                      Contains("COOPNAV_ISA=x86-64-v4") && Contains("does not report AVX-512"));
  REQUIRE_THROWS_WITH(ResolveKernels("x86-64-v4", true, nullptr),
                      Contains("COOPNAV_ISA=x86-64-v4") && Contains("no AVX-512 kernels"));
}

TEST_CASE("The process runs on the kernels its environment selects", "[nn][isa]") {
  const KernelTable& expected = ResolveKernels(std::getenv("COOPNAV_ISA"), CpuSupportsX86_64_V4(), Avx512Kernels());
  CHECK(&Kernels() == &expected);
  CHECK(coopnav::nn::KernelIsa() == expected.isa);
  // The test hook swaps the table and gives the previous override back.
  const KernelTable* previous = SetKernelsForTesting(&PortableKernels());
  CHECK(&Kernels() == &PortableKernels());
  SetKernelsForTesting(previous);
  CHECK(&Kernels() == &expected);
  if (Avx512Kernels() != nullptr) CHECK(std::string(Avx512Kernels()->isa) == "x86-64-v4");
}
