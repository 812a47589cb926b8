#include <furrow/core/strands.h>

#include <furrow/core/error.h>

#include <cmath>

namespace furrow {

void validate(const Strands& s, const std::string& what) {
  require(!s.offsets.empty() && s.offsets.front() == 0, what + ": offsets must start at 0");
  require(s.offsets.back() == s.point_count(), [&] {
    return what + ": offsets end at " + std::to_string(s.offsets.back()) + " but there are " +
           std::to_string(s.point_count()) + " points";
  });
  require(s.radii.size() == s.points.rows(), [&] {
    return what + ": " + std::to_string(s.radii.size()) + " radii for " + std::to_string(s.point_count()) + " points";
  });
  require(s.melanin_scale.empty() || static_cast<Index>(s.melanin_scale.size()) == s.strand_count(), [&] {
    return what + ": " + std::to_string(s.melanin_scale.size()) + " melanin scales for " +
           std::to_string(s.strand_count()) + " strands";
  });
  for (Index k = 0; k < s.strand_count(); ++k) {
    const Index b = s.offsets[k], e = s.offsets[k + 1];
    require(e - b >= 2, [&] {
      return what + ": strand " + std::to_string(k) + " has " + std::to_string(e - b) + " point(s); at least 2";
    });
    for (Index i = b; i < e; ++i) {
      require(s.points.row(i).allFinite(), [&] {
        return what + ": strand " + std::to_string(k) + " point " + std::to_string(i - b) + " is not finite";
      });
      require(std::isfinite(s.radii[i]) && s.radii[i] >= 0, [&] {
        return what + ": strand " + std::to_string(k) + " point " + std::to_string(i - b) + " has radius " +
               std::to_string(s.radii[i]) + "; expected a finite value >= 0";
      });
      if (i + 1 < e)
        require(s.radii[i] > 0 || s.radii[i + 1] > 0, [&] {
          return what + ": strand " + std::to_string(k) + " segment " + std::to_string(i - b) + " has zero radius at both ends";
        });
    }
    if (!s.melanin_scale.empty())
      require(std::isfinite(s.melanin_scale[k]) && s.melanin_scale[k] >= 0, [&] {
        return what + ": strand " + std::to_string(k) + " has melanin scale " + std::to_string(s.melanin_scale[k]) +
               "; expected a finite value >= 0";
      });
  }
}

}  // namespace furrow
