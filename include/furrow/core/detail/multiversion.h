#pragma once
/// \file
/// FURROW_MULTIVERSION: compile a hot kernel for baseline x86-64, AVX2 and AVX-512, and let the
/// loader pick the best one the machine has (GCC function multi-versioning; no -march=native).
/// Elsewhere (other compilers or architectures) it expands to nothing, and under ThreadSanitizer too:
/// the clones' ifunc resolvers run while the loader relocates the program, before TSan's runtime is
/// up, and an instrumented resolver faults there.

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__) && defined(__ELF__) && !defined(__SANITIZE_THREAD__)
#define FURROW_MULTIVERSION __attribute__((target_clones("default", "avx2", "avx512f")))
#else
#define FURROW_MULTIVERSION
#endif
