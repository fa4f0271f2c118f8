// Instruction sets of the kernels, chosen at run time: one binary for every x86-64 machine.
//
// Every kernel of the public headers exists once per instruction set (the same sources compiled
// with -march=x86-64-v4, x86-64-v3 or the build's baseline; kernels/isa_table.h). At first use
// the fastest set the CPU supports is chosen, or the one environment variable BSAC_ISA names
// (avx512, avx2, generic); a set the CPU lacks is refused. "generic" runs none of our SIMD code
// (OpenBLAS and LIBXSMM still pick their own kernels for the CPU). Results are bit-identical for
// 1 and 2 threads within one set, and agree across sets within the kernel tests' tolerances; they
// are not bit-identical across sets.
#pragma once

#include <string>
#include <vector>

namespace bsac::kernels {

enum class Isa { kGeneric, kAvx2, kAvx512 };

const char* IsaName(Isa isa);  // "generic", "avx2", "avx512"
// Throws std::invalid_argument listing the names.
Isa ParseIsa(const std::string& name);
bool IsaSupported(Isa isa);
// The sets this CPU runs, fastest first (generic always).
std::vector<Isa> SupportedIsas();

// The set in use, chosen at first call (BSAC_ISA, else the fastest supported). Throws
// std::invalid_argument when BSAC_ISA names an unknown set or one the CPU lacks.
Isa ActiveIsa();
// Switches the set in use (tests, benchmarks); throws std::invalid_argument for one the CPU
// lacks. Not while kernels run on other threads.
void UseIsa(Isa isa);
// "avx2 (this CPU: avx2, generic; BSAC_ISA unset)", for version and benchmark lines.
std::string IsaDescription();

}  // namespace bsac::kernels
