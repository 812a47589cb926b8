#pragma once
// Constants shared by the library's sources, defined once so that sources built together (CMake's
// unity builds) do not define them twice.
#include <numbers>

namespace furrow::detail {

inline constexpr double kPi = std::numbers::pi;

}  // namespace furrow::detail
