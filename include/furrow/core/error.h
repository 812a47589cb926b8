#pragma once
/// \file
/// The two exception types every public furrow function throws on bad input or failed I/O.
///
/// Messages name the element and what was expected, e.g.
/// "face 812 uses vertex 10452; the mesh has 10000 vertices". The CLI prints them as one
/// `error: ...` line and exits 1 (InvalidInput) or 2 (IoError).

#include <stdexcept>
#include <string>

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
  if (!condition) throw InvalidInput(message);
}

}  // namespace furrow
