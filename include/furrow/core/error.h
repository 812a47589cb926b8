#pragma once
/// \file
/// The two exception types every public furrow function throws on bad input or failed I/O.
///
/// Messages name the element and what was expected, e.g.
/// "face 812 uses vertex 10452; the mesh has 10000 vertices". The CLI prints them as one
/// `error: ...` line and exits 1 (InvalidInput) or 2 (IoError).

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace furrow {

/// Input that furrow cannot accept: malformed files, mismatched sizes, out-of-range indices, NaN.
class InvalidInput : public std::invalid_argument {
public:
  explicit InvalidInput(const std::string& message) : std::invalid_argument(message) {}
};

/// A file that cannot be opened, read, written or renamed.
class IoError : public std::runtime_error {
public:
  explicit IoError(const std::string& message) : std::runtime_error(message) {}
};

/// Throws InvalidInput(message) when `condition` is false. Active in every build type.
inline void require(bool condition, const std::string& message) {
  if (!condition) [[unlikely]] throw InvalidInput(message);
}

/// The same with the message built only on failure: `message()` returns it. For checks inside
/// per-element loops (per pixel, face, frame), where building a string every pass would cost more
/// than the check: `require(std::isfinite(v), [&] { return "pixel " + std::to_string(i) + " ..."; });`
template <typename MakeMessage>
  requires std::is_invocable_r_v<std::string, MakeMessage>
inline void require(bool condition, MakeMessage&& message) {
  if (!condition) [[unlikely]] throw InvalidInput(std::forward<MakeMessage>(message)());
}

}  // namespace furrow
