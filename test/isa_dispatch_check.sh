#!/usr/bin/env bash
# AVX-512 code is reachable only through the dispatched kernels (docs/performance.md, "ISA
# dispatch"): every function of BINARY that holds an EVEX-encoded instruction (AVX-512, in any
# vector width) must belong to the AVX-512 copy of the nn kernels, i.e. to the namespace
# coopnav::nn::detail::isa_v4 or to the renamed Eigen it instantiates (coopnav_eigen_avx512).
# Anything else would be AVX-512 code that an x86-64-v3 CPU could run into. The check also
# requires that copy to be present (so it cannot pass by finding nothing).
#   test/isa_dispatch_check.sh BINARY...
set -euo pipefail
status=0
for bin in "$@"; do
  # Function headers "ADDR <symbol>:" and instruction lines "ADDR:<TAB>bytes<TAB>mnemonic";
  # byte 0x62 opens an EVEX instruction (in 64-bit mode it is nothing else), possibly after an
  # address-size or segment prefix. Wrapped byte lines have no mnemonic and are skipped.
  evex=$(objdump -d "$bin")
  funcs=$(printf '%s\n' "$evex" | awk -F'\t' '
    /^[0-9a-f]+ <.*>:$/ { f = $0; sub(/^[0-9a-f]+ </, "", f); sub(/>:$/, "", f); next }
    NF >= 3 && ($2 ~ /^62 / || $2 ~ /^(64|65|67) 62 /) { print f }' | sort -u | c++filt)
  inside=$(printf '%s\n' "$funcs" | grep -cE 'coopnav_eigen_avx512|coopnav::nn::detail::isa_v4' || true)
  outside=$(printf '%s\n' "$funcs" | grep -vE 'coopnav_eigen_avx512|coopnav::nn::detail::isa_v4' | grep -v '^$' || true)
  if [ -n "$outside" ]; then
    echo "isa_dispatch_check: $bin: AVX-512 instructions outside the dispatched kernels:"
    printf '%s\n' "$outside" | head -20
    status=1
  elif [ "$inside" -eq 0 ]; then
    echo "isa_dispatch_check: $bin: no AVX-512 kernels found (is COOPNAV_DISPATCH on?)"
    status=1
  else
    echo "isa_dispatch_check: $bin: AVX-512 code in $inside functions, all in the dispatched kernels"
  fi
done
exit $status
