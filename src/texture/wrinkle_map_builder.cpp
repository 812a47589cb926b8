#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/texture/wrinkle_map_builder.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace furrow {

void validate(const WrinkleMapOptions& o) {
  require(std::isfinite(o.temperature) && o.temperature > 0,
          "wrinkle-map temperature must be a positive number; got " + std::to_string(o.temperature));
  require(std::isfinite(o.neutral_score) && o.neutral_score >= 0,
          "wrinkle-map neutral score must be 0 or more; got " + std::to_string(o.neutral_score));
  require(std::isfinite(o.paper_temperature) && o.paper_temperature > 0,
          "wrinkle-map paper temperature must be a positive number; got " + std::to_string(o.paper_temperature));
}

namespace {

std::string shape_of(const ImageF& m) {
  return std::to_string(m.width) + " x " + std::to_string(m.height) + " x " + std::to_string(m.channels);
}

void check_finite(const ImageF& m, const std::string& what) {
  for (std::size_t i = 0; i < m.pixels.size(); ++i) {
    if (!std::isfinite(m.pixels[i])) {
      const std::size_t p = i / static_cast<std::size_t>(m.channels);
      throw InvalidInput(what + " has a non-finite value at texel (" + std::to_string(p % m.width) + ", " +
                         std::to_string(p / m.width) + ")");
    }
  }
}

constexpr float kNoLogit = -std::numeric_limits<float>::infinity();

// Running softmax state of one kind (compression or expansion) at one resolution.
struct Accumulator {
  std::vector<float> m, z;       // per texel: running max logit and normaliser
  std::vector<float> acc;        // per texel x channel: running weighted sum (scaled by exp(-m))
  std::vector<std::uint8_t> hit; // per texel: some expression took part
};

// One resolution: a texel map, the neutral (linear for albedo), and the two accumulators.
struct Layer {
  std::shared_ptr<const TexelMap> map;
  ImageF neutral_stored;  // as given (sRGB or linear, or data)
  ImageF neutral;         // linear (albedo) or data (displacement)
  Index blend_channels = 1;  // colour channels blended (alpha is the neutral's)
  Accumulator compress, expand;

  void init(double score, double inv_t) {
    const std::size_t n = static_cast<std::size_t>(map->width()) * map->height();
    const std::size_t c = static_cast<std::size_t>(blend_channels);
    const bool neutral_candidate = score > 0;
    const float l0 = neutral_candidate ? static_cast<float>(score * inv_t + std::log(score)) : kNoLogit;
    for (Accumulator* a : {&compress, &expand}) {
      a->m.assign(n, l0);
      a->z.assign(n, neutral_candidate ? 1.0f : 0.0f);
      a->acc.assign(n * c, 0.0f);
      a->hit.assign(n, 0);
      if (neutral_candidate) {
        for (std::size_t i = 0; i < n; ++i) {
          for (std::size_t k = 0; k < c; ++k) a->acc[i * c + k] = neutral.pixels[i * neutral.channels + k];
        }
      }
    }
  }

  // Folds texel i of an expression with logit l and texture x (blend_channels values).
  static inline void fold(Accumulator& a, std::size_t i, std::size_t c, float l, const float* x) {
    float* acc = &a.acc[i * c];
    a.hit[i] = 1;
    if (l > a.m[i]) {
      const float s = std::exp(a.m[i] - l);  // 0 when m is -inf
      a.z[i] = a.z[i] * s + 1.0f;
      for (std::size_t k = 0; k < c; ++k) acc[k] = acc[k] * s + x[k];
      a.m[i] = l;
    } else {
      const float e = std::exp(l - a.m[i]);
      a.z[i] += e;
      for (std::size_t k = 0; k < c; ++k) acc[k] += e * x[k];
    }
  }

  // Folds one expression: per-vertex weights wc, we; its texture (nullptr = the neutral's). furrow's
  // aggregation: the texels it compresses (expands), logit w / T + ln w; the paper's: every covered
  // texel, logit w / T.
  void add(const VectorXf& wc, const VectorXf& we, const ImageF* texture, float inv_t, bool paper) {
    const TexelMap& tm = *map;
    const std::size_t c = static_cast<std::size_t>(blend_channels);
    const Index tc = texture ? texture->channels : neutral.channels;
    const float* tex = texture ? texture->pixels.data() : neutral.pixels.data();
    const TexelRef* refs = tm.texel_data();
    const std::size_t n = static_cast<std::size_t>(tm.width()) * tm.height();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const TexelRef& t = refs[i];
        if (t.triangle < 0) continue;
        const auto& tri = tm.triangle_vertices(t.triangle);
        const float b0 = 1.0f - t.b1 - t.b2;
        const float c0 = wc[tri[0]], c1 = wc[tri[1]], c2 = wc[tri[2]];
        const float e0 = we[tri[0]], e1 = we[tri[1]], e2 = we[tri[2]];
        const float* x = tex + i * static_cast<std::size_t>(tc);
        if (paper) {
          fold(compress, i, c, (b0 * c0 + t.b1 * c1 + t.b2 * c2) * inv_t, x);
          fold(expand, i, c, (b0 * e0 + t.b1 * e1 + t.b2 * e2) * inv_t, x);
          continue;
        }
        if (c0 > 0 || c1 > 0 || c2 > 0) {
          const float w = b0 * c0 + t.b1 * c1 + t.b2 * c2;
          if (w > 0) fold(compress, i, c, w * inv_t + std::log(w), x);
        }
        if (e0 > 0 || e1 > 0 || e2 > 0) {
          const float w = b0 * e0 + t.b1 * e1 + t.b2 * e2;
          if (w > 0) fold(expand, i, c, w * inv_t + std::log(w), x);
        }
      }
    });
  }

  ImageF result(const Accumulator& a) const {
    ImageF out = neutral_stored;  // untouched texels keep the neutral's stored values, bit for bit
    const std::size_t c = static_cast<std::size_t>(blend_channels);
    const std::size_t n = a.z.size();
    const bool srgb = neutral_stored.color_space == ColorSpace::srgb;
    const std::size_t oc = static_cast<std::size_t>(out.channels);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        if (!a.hit[i]) continue;
        const float inv_z = 1.0f / a.z[i];
        for (std::size_t k = 0; k < c; ++k) {
          const float v = a.acc[i * c + k] * inv_z;
          out.pixels[i * oc + k] = srgb ? linear_to_srgb(v) : v;
        }
      }
    });
    return out;
  }
};

}  // namespace

struct WrinkleMapBuilder::Impl {
  Mesh neutral;
  WrinkleMapOptions options;
  TensionEvaluator evaluator;
  Layer albedo, displacement;
  bool same_layout = false;  // albedo and displacement share one texel map
  bool finished = false;
  std::vector<std::string> names;
  std::vector<VectorXf> wc, we;  // per expression, per vertex (kept for weight maps)

  Impl(const Mesh& n, const WrinkleMapOptions& o) : neutral(n), options(o), evaluator(n, o.tension) {}
};

WrinkleMapBuilder::WrinkleMapBuilder(const Mesh& neutral, const ImageF& neutral_albedo,
                                     const ImageF& neutral_displacement, const WrinkleMapOptions& options) {
  validate(options);
  require(neutral.has_uvs(), "the neutral mesh has no texture coordinates; wrinkle maps need a UV layout");
  require(!neutral_albedo.empty() && (neutral_albedo.channels == 3 || neutral_albedo.channels == 4),
          "the neutral albedo must have 3 or 4 channels; it is " + shape_of(neutral_albedo));
  require(neutral_albedo.color_space != ColorSpace::data, "the neutral albedo must be sRGB or linear colour, not data");
  require(!neutral_displacement.empty() && neutral_displacement.channels == 1,
          "the neutral displacement must have 1 channel; it is " + shape_of(neutral_displacement));
  check_finite(neutral_albedo, "the neutral albedo");
  check_finite(neutral_displacement, "the neutral displacement");
  impl_ = std::make_unique<Impl>(neutral, options);
  Impl& s = *impl_;
  s.albedo.map = std::make_shared<TexelMap>(neutral, neutral_albedo.width, neutral_albedo.height, options.texels);
  s.same_layout = neutral_displacement.width == neutral_albedo.width && neutral_displacement.height == neutral_albedo.height;
  s.displacement.map = s.same_layout ? s.albedo.map
                                     : std::make_shared<TexelMap>(neutral, neutral_displacement.width,
                                                                  neutral_displacement.height, options.texels);
  s.albedo.neutral_stored = neutral_albedo;
  s.albedo.neutral = neutral_albedo.color_space == ColorSpace::srgb ? to_linear(neutral_albedo) : neutral_albedo;
  s.albedo.blend_channels = 3;
  s.displacement.neutral_stored = neutral_displacement;
  s.displacement.neutral = neutral_displacement;
  s.displacement.blend_channels = 1;
  // the paper's form has no neutral candidate
  const double score = options.aggregation == WrinkleAggregation::paper ? 0.0 : options.neutral_score;
  s.albedo.init(score, 1.0 / options.temperature);
  s.displacement.init(score, 1.0 / options.temperature);
}

WrinkleMapBuilder::~WrinkleMapBuilder() = default;
WrinkleMapBuilder::WrinkleMapBuilder(WrinkleMapBuilder&&) noexcept = default;
WrinkleMapBuilder& WrinkleMapBuilder::operator=(WrinkleMapBuilder&&) noexcept = default;

ExpressionSummary WrinkleMapBuilder::add(const std::string& name, PositionsRef positions, const ImageF& albedo,
                                         const ImageF& displacement) {
  Impl& s = *impl_;
  require(!s.finished, "expression " + name + " added after the wrinkle maps were finished");
  require(!name.empty(), "an expression needs a name");
  require(std::find(s.names.begin(), s.names.end(), name) == s.names.end(),
          "expression " + name + " is listed twice");
  const std::string where = "expression " + name;
  require(positions.rows() == s.neutral.vertex_count(),
          where + " mesh has " + std::to_string(positions.rows()) + " vertices; the neutral has " +
              std::to_string(s.neutral.vertex_count()));
  const ImageF& na = s.albedo.neutral_stored;
  const ImageF& nd = s.displacement.neutral_stored;
  ImageF albedo_linear;
  if (!albedo.empty()) {
    require(albedo.width == na.width && albedo.height == na.height && albedo.channels == na.channels,
            where + " albedo is " + shape_of(albedo) + "; the neutral albedo is " + shape_of(na));
    require(albedo.color_space == na.color_space,
            where + " albedo is in another colour space than the neutral albedo");
    check_finite(albedo, where + " albedo");
    albedo_linear = albedo.color_space == ColorSpace::srgb ? to_linear(albedo) : albedo;
  }
  if (!displacement.empty()) {
    require(displacement.width == nd.width && displacement.height == nd.height && displacement.channels == 1,
            where + " displacement is " + shape_of(displacement) + "; the neutral displacement is " + shape_of(nd));
    check_finite(displacement, where + " displacement");
  }
  const TensionResult t = s.evaluator.evaluate(positions);  // throws on NaN, naming the vertex
  ExpressionSummary sum;
  sum.name = name;
  for (Index v = 0; v < t.vertex_count(); ++v) {
    sum.compressed_vertices += t.w_compress[v] > 0;
    sum.expanded_vertices += t.w_stretch[v] > 0;
    sum.max_compress = std::max(sum.max_compress, t.w_compress[v]);
    sum.max_expand = std::max(sum.max_expand, t.w_stretch[v]);
  }
  const bool paper = s.options.aggregation == WrinkleAggregation::paper;
  const float inv_t = static_cast<float>(1.0 / (paper ? s.options.paper_temperature : s.options.temperature));
  s.albedo.add(t.w_compress, t.w_stretch, albedo.empty() ? nullptr : &albedo_linear, inv_t, paper);
  s.displacement.add(t.w_compress, t.w_stretch, displacement.empty() ? nullptr : &displacement, inv_t, paper);
  s.names.push_back(name);
  if (s.options.keep_weights) {
    s.wc.push_back(t.w_compress);
    s.we.push_back(t.w_stretch);
  }
  return sum;
}

Index WrinkleMapBuilder::expression_count() const { return static_cast<Index>(impl_->names.size()); }
const std::vector<std::string>& WrinkleMapBuilder::expression_names() const { return impl_->names; }
const TexelMap& WrinkleMapBuilder::albedo_texels() const { return *impl_->albedo.map; }
const TexelMap& WrinkleMapBuilder::displacement_texels() const { return *impl_->displacement.map; }

WrinkleMaps WrinkleMapBuilder::finish() {
  Impl& s = *impl_;
  require(!s.names.empty(), "no expressions: wrinkle maps need at least one expression scan");
  require(!s.finished, "the wrinkle maps were already finished");
  s.finished = true;
  WrinkleMaps m;
  m.albedo_neutral = s.albedo.neutral_stored;
  m.albedo_compressed = s.albedo.result(s.albedo.compress);
  m.albedo_expanded = s.albedo.result(s.albedo.expand);
  m.displacement_neutral = s.displacement.neutral_stored;
  m.displacement_compressed = s.displacement.result(s.displacement.compress);
  m.displacement_expanded = s.displacement.result(s.displacement.expand);
  // The accumulators are no longer needed; the maxima and normalisers stay for weight_maps().
  for (Layer* l : {&s.albedo, &s.displacement}) {
    for (Accumulator* a : {&l->compress, &l->expand}) std::vector<float>().swap(a->acc);
  }
  return m;
}

namespace {

// Softmax weight of a candidate with weight w at texel i, given the final max and normaliser:
// furrow's logit w / T + ln w (w > 0 only), or the paper's w / T (every w).
inline float softmax_weight(float w, float inv_t, float m, float z, bool paper) {
  if (!(z > 0)) return 0.0f;
  if (paper) return std::exp(w * inv_t - m) / z;
  if (!(w > 0)) return 0.0f;
  return std::exp(w * inv_t + std::log(w) - m) / z;
}

}  // namespace

ExpressionWeightMaps WrinkleMapBuilder::weight_maps(Index j) const {
  const Impl& s = *impl_;
  require(s.finished, "weight maps exist only after the wrinkle maps are finished");
  require(s.options.keep_weights, "weight maps need WrinkleMapOptions::keep_weights");
  require(j >= 0 && j < static_cast<Index>(s.wc.size()),
          "expression " + std::to_string(j) + " is out of range (" + std::to_string(s.wc.size()) + " expressions)");
  const Layer& l = s.albedo;
  const TexelMap& tm = *l.map;
  ExpressionWeightMaps out;
  out.name = s.names[static_cast<std::size_t>(j)];
  out.compress = ImageF(tm.height(), tm.width(), 1, ColorSpace::data);
  out.expand = ImageF(tm.height(), tm.width(), 1, ColorSpace::data);
  out.tension = ImageF(tm.height(), tm.width(), 1, ColorSpace::data);
  const VectorXf& wc = s.wc[static_cast<std::size_t>(j)];
  const VectorXf& we = s.we[static_cast<std::size_t>(j)];
  const bool paper = s.options.aggregation == WrinkleAggregation::paper;
  const float inv_t = static_cast<float>(1.0 / (paper ? s.options.paper_temperature : s.options.temperature));
  const TexelRef* refs = tm.texel_data();
  const std::size_t n = static_cast<std::size_t>(tm.width()) * tm.height();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const TexelRef& t = refs[i];
      if (t.triangle < 0) continue;
      const auto& tri = tm.triangle_vertices(t.triangle);
      const float b0 = 1.0f - t.b1 - t.b2;
      const float c = b0 * wc[tri[0]] + t.b1 * wc[tri[1]] + t.b2 * wc[tri[2]];
      const float e = b0 * we[tri[0]] + t.b1 * we[tri[1]] + t.b2 * we[tri[2]];
      out.compress.pixels[i] = softmax_weight(c, inv_t, l.compress.m[i], l.compress.z[i], paper);
      out.expand.pixels[i] = softmax_weight(e, inv_t, l.expand.m[i], l.expand.z[i], paper);
      out.tension.pixels[i] = c - e;
    }
  });
  return out;
}

ExpressionWeightMaps WrinkleMapBuilder::neutral_weight_maps() const {
  const Impl& s = *impl_;
  require(s.finished, "weight maps exist only after the wrinkle maps are finished");
  const Layer& l = s.albedo;
  const TexelMap& tm = *l.map;
  ExpressionWeightMaps out;
  out.name = "neutral";
  out.compress = ImageF(tm.height(), tm.width(), 1, ColorSpace::data, 1.0f);
  out.expand = ImageF(tm.height(), tm.width(), 1, ColorSpace::data, 1.0f);
  out.tension = ImageF(tm.height(), tm.width(), 1, ColorSpace::data, 0.0f);
  const double score = s.options.aggregation == WrinkleAggregation::paper ? 0.0 : s.options.neutral_score;
  const float l0 = score > 0 ? static_cast<float>(score / s.options.temperature + std::log(score)) : kNoLogit;
  const std::size_t n = static_cast<std::size_t>(tm.width()) * tm.height();
  for (std::size_t i = 0; i < n; ++i) {
    for (auto [img, acc] : {std::pair{&out.compress, &l.compress}, std::pair{&out.expand, &l.expand}}) {
      if (!acc->hit[i]) continue;
      img->pixels[i] = score > 0 ? std::exp(l0 - acc->m[i]) / acc->z[i] : 0.0f;
    }
  }
  return out;
}

}  // namespace furrow
