#include <furrow/core/error.h>
#include <furrow/geometry/tension_calibration.h>

#include <algorithm>
#include <cmath>

namespace furrow {
namespace {

// The q-th quantile (q in [0, 1]) of sorted values, linear between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

std::vector<double> percentiles(const std::vector<double>& sorted) {
  std::vector<double> q;
  if (sorted.empty()) return q;
  q.reserve(101);
  for (int k = 0; k <= 100; ++k) q.push_back(quantile(sorted, k / 100.0));
  return q;
}

}  // namespace

void validate(const TensionCalibrationOptions& o) {
  require(std::isfinite(o.percentile) && o.percentile > 0 && o.percentile <= 100,
          "the calibration percentile must be in (0, 100]; found " + std::to_string(o.percentile));
  require(std::isfinite(o.target_weight) && o.target_weight > 0 && o.target_weight <= 1,
          "the calibration's target weight must be in (0, 1]; found " + std::to_string(o.target_weight));
  require(o.min_vertices >= 0, "the calibration's minimum vertex count must be >= 0");
}

TensionCalibration calibrate_tension(const Mesh& rest, const std::vector<std::string>& names,
                                     const std::vector<MatrixX3fR>& frames, const TensionOptions& tension,
                                     const TensionCalibrationOptions& options) {
  validate(options);
  require(names.size() == frames.size(), "calibration: " + std::to_string(names.size()) + " names for " +
                                             std::to_string(frames.size()) + " expression meshes");
  const Index nv = rest.vertex_count();
  for (std::size_t k = 0; k < options.vertices.size(); ++k) {
    const Index v = options.vertices[k];
    require(v >= 0 && v < nv, [&] {
      return "calibration: counted vertex " + std::to_string(k) + " is " + std::to_string(v) + "; the mesh has " +
             std::to_string(nv) + " vertices";
    });
  }
  TensionOptions t = tension;
  t.strength = 1.0;
  t.bias = 0.0;
  const TensionEvaluator evaluator(rest, t);
  std::vector<Index> counted = options.vertices;
  if (counted.empty()) {
    counted.resize(static_cast<std::size_t>(nv));
    for (Index v = 0; v < nv; ++v) counted[static_cast<std::size_t>(v)] = v;
  } else {
    std::sort(counted.begin(), counted.end());
    counted.erase(std::unique(counted.begin(), counted.end()), counted.end());
  }

  TensionCalibration c;
  c.percentile = options.percentile;
  c.target_weight = options.target_weight;
  c.counted_vertices = static_cast<Index>(counted.size());
  const double q = options.percentile / 100.0;
  std::vector<double> references;
  TensionResult r;
  for (std::size_t j = 0; j < frames.size(); ++j) {
    evaluator.evaluate(frames[j], r);
    std::vector<double> compress, stretch;
    for (Index v : counted) {
      const double m = r.merged[v];
      if (m > 0) compress.push_back(m);
      else if (m < 0) stretch.push_back(-m);
    }
    std::sort(compress.begin(), compress.end());
    std::sort(stretch.begin(), stretch.end());
    ExpressionTensionStatistics s;
    s.name = names[j];
    s.compressed_vertices = static_cast<Index>(compress.size());
    s.stretched_vertices = static_cast<Index>(stretch.size());
    s.compress_percentile = quantile(compress, q);
    s.stretch_percentile = quantile(stretch, q);
    s.max_compress = compress.empty() ? 0.0 : compress.back();
    s.max_stretch = stretch.empty() ? 0.0 : stretch.back();
    s.compress_quantiles = percentiles(compress);
    s.stretch_quantiles = percentiles(stretch);
    s.counted = s.compressed_vertices >= std::max<Index>(options.min_vertices, 1) && s.compress_percentile > 0;
    if (s.counted) references.push_back(s.compress_percentile);
    c.expressions.push_back(std::move(s));
  }
  if (references.empty()) {
    c.fallback = true;
    c.strength = 1.0;
    return c;
  }
  std::sort(references.begin(), references.end());
  const std::size_t n = references.size();
  c.reference_tension = n % 2 == 1 ? references[n / 2] : 0.5 * (references[n / 2 - 1] + references[n / 2]);
  c.strength = options.target_weight / c.reference_tension;
  return c;
}

}  // namespace furrow
