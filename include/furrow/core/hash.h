#pragma once
/// \file
/// Integer hashing for seeds and streams: the one SplitMix64 of furrow (the sampler's streams,
/// model/sampling.h, and the path tracer's per-pixel seeds, render/path_tracer.h).

#include <cstdint>

namespace furrow {

/// SplitMix64's output function (Steele, Lea and Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a bijective mix of x + the golden-ratio increment.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace furrow
