// furrow dataset: samples as pure functions of (config, seed, index), rendered in parallel, written
// atomically with `_meta.json` last as each sample's completion marker (docs/dataset.md).
#include <furrow/dataset/dataset.h>

#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>
#include <furrow/dataset/outputs.h>
#include <furrow/texture/skin_tone.h>
#include <furrow/io/npy.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/output_dir.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/render/face_render.h>
#include <furrow/texture/procedural_maps.h>

#include <nlohmann/json.hpp>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kStudiolights = "/usr/share/blender/datafiles/studiolights/world";
// Streams of Rng::for_stream(seed, stream, index): one per drawn quantity, so adding one changes no other.
constexpr std::uint64_t kStreamCamera = 0x63616d65;   // "came"
constexpr std::uint64_t kStreamLight = 0x6c696768;    // "ligh"
constexpr std::uint64_t kStreamRender = 0x726e6472;   // "rndr"
constexpr std::uint64_t kStreamCapture = 0x63617074;  // "capt"
constexpr std::uint64_t kStreamNeutral = 0x6e657574;  // "neut"
constexpr std::uint64_t kStreamTension = 0x74656e73;  // "tens"
constexpr std::uint64_t kStreamSeverity = 0x73657672;  // "sevr"
constexpr std::uint64_t kStreamShape = 0x73686170;     // "shap"
constexpr std::uint64_t kStreamTexture = 0x74657874;   // "text"
constexpr std::uint64_t kStreamTone = 0x746f6e65;      // "tone"
constexpr std::uint64_t kStreamEyes = 0x65796573;      // "eyes"
constexpr std::uint64_t kStreamHair = 0x68616972;      // "hair"

std::string id6(std::int64_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "%06" PRId64, i);
  return b;
}

fs::path environment_path(const std::string& e) {
  if (fs::path(e).has_extension() || e.find('/') != std::string::npos) return e;
  return fs::path(kStudiolights) / (e + ".exr");
}

bool is_temporary(const std::string& name) { return name.find(".tmp-") != std::string::npos; }

// The sample a file name belongs to (its leading digits), or -1.
std::int64_t sample_of(const std::string& name) {
  std::size_t k = 0;
  while (k < name.size() && name[k] >= '0' && name[k] <= '9') ++k;
  if (k < 6 || k > 12 || (k < name.size() && name[k] != '.' && name[k] != '_')) return -1;
  return std::stoll(name.substr(0, k));
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw IoError("cannot read " + p.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json r = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(r);
  }
  return rows;
}

std::string dataset_json_text(const DatasetConfig& config, bool pairs) {
  json j;
  j["furrow_dataset_output"] = 1;
  j["config"] = json::parse(canonical_json(config));
  j["variants"] = dataset_variants(pairs);
  j["layout"] = "Microsoft Face Synthetics ({id:06d}.png, _seg.png, _ldmks.txt) plus furrow's extras";
  j["sample_files"] = sample_files(0);
  return j.dump(2) + "\n";
}

// The face model as the dataset reads it: an ICT-FaceKit folder with the config's shapes, and with
// identity modes only when shapes are drawn from it ("shape": "model"; else identities are the
// library's own); anything else through read_face_model.
FaceModel load_model(const DatasetConfig& c) {
  const fs::path p(c.model);
  const bool drawn = c.shape.source == DatasetShape::Source::model;
  if (fs::is_directory(p) && fs::exists(p / "generic_neutral_mesh.obj")) {
    IctModelOptions o;
    o.identity_modes = drawn ? c.shape.modes : 0;
    o.identity_modes_file = drawn ? c.shape.identity_modes : std::string();
    o.expressions = c.shapes;
    try {
      return read_ict_face_model(p, o);
    } catch (const InvalidInput& e) {
      if (!drawn) throw;
      throw InvalidInput(std::string("shape: ") + e.what());
    }
  }
  require(c.shapes.empty(), "expression.shapes: only for an ICT-FaceKit model folder (" + c.model + ")");
  require(!drawn || (c.shape.identity_modes.empty() && c.shape.modes < 0),
          "shape.identity_modes and shape.modes: only for an ICT-FaceKit model folder (" + c.model + ")");
  return read_face_model(p);
}

}  // namespace

ShardSpec parse_shard(const std::string& text) {
  ShardSpec s;
  const std::size_t slash = text.find('/');
  auto bad = [&]() -> InvalidInput {
    return InvalidInput("--shard " + text + ": expected I/N with 0 <= I < N (e.g. 0/4, or $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)");
  };
  if (slash == std::string::npos) throw bad();
  try {
    std::size_t u1 = 0, u2 = 0;
    const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
    if (a.empty() || b.empty() || a[0] == '-' || b[0] == '-' || a[0] == '+' || b[0] == '+') throw bad();
    s.index = std::stoll(a, &u1);
    s.count = std::stoll(b, &u2);
    if (u1 != a.size() || u2 != b.size()) throw bad();
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (s.count < 1 || s.count > 1'000'000'000 || s.index < 0 || s.index >= s.count) throw bad();
  return s;
}

std::pair<std::int64_t, std::int64_t> shard_range(std::int64_t count, const ShardSpec& shard) {
  // count <= 1e9 and N <= 1e9: the products fit in 64 bits
  const std::int64_t lo = count * shard.index / shard.count;
  const std::int64_t hi = count * (shard.index + 1) / shard.count;
  return {lo, hi};
}

std::vector<std::string> sample_files(std::int64_t index) {
  const std::string p = id6(index);
  return {p + ".png", p + "_seg.png", p + "_ldmks.txt", p + "_normals.png", p + "_normals.exr",
          p + "_depth.exr", p + "_dense_ldmks.npy", p + "_meta.json"};
}

std::vector<std::string> dataset_variants(bool ablation_pairs) {
  if (!ablation_pairs) return {""};
  return {"full", "none", "displacement", "albedo"};
}

// --force: deletes what a furrow dataset folder holds (dataset.json, manifest.json, shards/, and the
// samples and temporaries of its variant folders), and nothing else; a folder holding anything else
// is refused before anything is deleted.
void remove_dataset_dir(const fs::path& out) {
  check_replaceable(out);
  if (!fs::is_directory(fs::symlink_status(out)))
    throw IoError("--out " + out.string() + " exists and is not a folder; --force replaces only a furrow dataset");
  if (!fs::is_regular_file(out / "dataset.json"))
    throw IoError("--out " + out.string() + " is not a furrow dataset (no dataset.json); --force replaces only a "
                  "dataset furrow made: remove it yourself or give another folder");
  std::vector<std::string> variants;
  try {
    variants = json::parse(read_all(out / "dataset.json")).at("variants").get<std::vector<std::string>>();
  } catch (const std::exception& e) {
    throw IoError("--out " + out.string() + ": its dataset.json cannot be read (" + e.what() +
                  "), so which files are furrow's is unknown; remove the folder yourself");
  }
  auto temporary_of = [](const std::string& name, const char* file) {
    return name.rfind(std::string(file) + ".tmp-", 0) == 0;
  };
  std::vector<std::string> owned, foreign;
  for (auto it = fs::recursive_directory_iterator(out); it != fs::recursive_directory_iterator(); ++it) {
    if (fs::is_directory(it->symlink_status())) continue;
    const fs::path rel = it->path().lexically_relative(out);
    const std::string name = rel.filename().string(), parent = rel.parent_path().generic_string();
    const bool mine =
        (parent.empty() && (name == "dataset.json" || name == "manifest.json" || temporary_of(name, "dataset.json") ||
                            temporary_of(name, "manifest.json"))) ||
        (!rel.empty() && *rel.begin() == "shards") ||
        (std::find(variants.begin(), variants.end(), parent) != variants.end() && sample_of(name) >= 0);
    (mine ? owned : foreign).push_back(rel.generic_string());
  }
  if (!foreign.empty()) {
    std::sort(foreign.begin(), foreign.end());
    throw IoError("--out " + out.string() + " holds " + std::to_string(foreign.size()) + " file" +
                  (foreign.size() == 1 ? "" : "s") + " that are not the dataset's (" + some_names(foreign) +
                  "); move them out before replacing it with --force");
  }
  remove_files_and_empty_folders(out, owned);
}

std::string file_fnv1a64(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path.string());
  std::uint64_t h = 0xcbf29ce484222325ull;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    for (std::streamsize k = 0; k < in.gcount(); ++k) {
      h ^= static_cast<unsigned char>(buf[k]);
      h *= 0x100000001b3ull;
    }
  }
  if (in.bad()) throw IoError("cannot read " + path.string());
  char out[17];
  std::snprintf(out, sizeof out, "%016" PRIx64, h);
  return out;
}

// ---- drawing samples ------------------------------------------------------------------------------

namespace {
SamplingOptions sampling_options(const DatasetConfig& c) {
  SamplingOptions o;
  o.sample_identity = false;
  o.sample_expression = c.expression_source == DatasetConfig::ExpressionSource::prior;
  o.sample_pose = true;
  o.pose.yaw = {c.yaw.sigma_deg, c.yaw.limit_deg};
  o.pose.pitch = {c.pitch.sigma_deg, c.pitch.limit_deg};
  o.pose.roll = {c.roll.sigma_deg, c.roll.limit_deg};
  return o;
}
}  // namespace

SampleDrawer::SampleDrawer(const DatasetConfig& config, const std::vector<std::string>& expression_names,
                           std::vector<MatrixXfR> captures, Index identity_modes)
    : config_(config),
      expression_count_(static_cast<Index>(expression_names.size())),
      identity_modes_(identity_modes),
      sampler_(expression_names, 0, sampling_options(config)),
      captures_(std::move(captures)) {
  require(config_.shape.source != DatasetShape::Source::model || identity_modes_ > 0,
          "shape.source: \"model\" draws each identity's shape from the model's identity modes; model " +
              config_.model + " has none (ICT-FaceKit: its identityNNN.obj, or shape.identity_modes)");
  if (config_.expression_source == DatasetConfig::ExpressionSource::capture) {
    require(!captures_.empty(), "expression.captures: no capture given");
    for (const MatrixXfR& m : captures_) {
      require(m.rows() > 0, "expression.captures: a capture without frames");
      require(m.cols() == expression_count_, "expression.captures: a capture mapped to " + std::to_string(m.cols()) +
                                                 " shapes; the model has " + std::to_string(expression_count_));
    }
  }
}

std::int64_t SampleDrawer::identity_of(std::int64_t index) const {
  const std::int64_t identity = index / config_.samples_per_identity;
  return config_.identity_count > 0 ? identity % config_.identity_count : identity;
}

std::size_t SampleDrawer::texture_source_of(std::int64_t identity) const {
  const auto n = static_cast<std::int64_t>(config_.identities.size());
  if (config_.shape.source != DatasetShape::Source::model) return static_cast<std::size_t>(identity % n);
  // Drawn shapes wear a texture source drawn per identity, independently of the shape.
  const double u = Rng::for_stream(config_.seed, kStreamTexture, static_cast<std::uint64_t>(identity)).uniform();
  return static_cast<std::size_t>(std::min<std::int64_t>(n - 1, static_cast<std::int64_t>(u * static_cast<double>(n))));
}

SampleSpec SampleDrawer::draw(std::int64_t index) const {
  const DatasetConfig& c = config_;
  SampleSpec s;
  s.index = index;
  s.identity = identity_of(index);
  s.library_entry = texture_source_of(s.identity);
  if (c.shape.source == DatasetShape::Source::model) {
    // The paper's identities: a shape from the model's prior per dataset identity.
    Rng shape = Rng::for_stream(c.seed, kStreamShape, static_cast<std::uint64_t>(s.identity));
    s.shape.resize(identity_modes_);
    for (Index k = 0; k < identity_modes_; ++k)
      s.shape[k] = static_cast<float>(c.shape.scale * shape.truncated_normal(1.0, c.shape.truncation));
  }
  const FaceSample f = sampler_.sample(c.seed, index);
  s.pose = f.pose;
  if (c.expression_source == DatasetConfig::ExpressionSource::prior) {
    s.expression = f.expression;
    if (c.neutral_share > 0 && Rng::for_stream(c.seed, kStreamNeutral, static_cast<std::uint64_t>(index)).uniform() < c.neutral_share)
      s.expression.setZero();
  } else {
    Rng rng = Rng::for_stream(c.seed, kStreamCapture, static_cast<std::uint64_t>(index));
    s.capture = static_cast<std::size_t>(rng.uniform() * static_cast<double>(captures_.size()));
    const MatrixXfR& m = captures_[s.capture];
    s.capture_frame = static_cast<std::int64_t>(rng.uniform() * static_cast<double>(m.rows()));
    s.expression = m.row(s.capture_frame).transpose();
  }
  {
    Rng rng = Rng::for_stream(c.seed, kStreamCamera, static_cast<std::uint64_t>(index));
    s.fov_deg = c.fov_deg.at(rng.uniform());
    s.fill = c.fill.at(rng.uniform());
  }
  {
    Rng rng = Rng::for_stream(c.seed, kStreamLight, static_cast<std::uint64_t>(index));
    s.environment = static_cast<std::size_t>(rng.uniform() * static_cast<double>(c.environments.size()));
    s.env_rotation_deg = c.env_rotation_deg.at(rng.uniform());
    s.env_strength = c.env_strength.at(rng.uniform());
  }
  s.render_seed = Rng::for_stream(c.seed, kStreamRender, static_cast<std::uint64_t>(index)).next();
  if (c.skin_ita_deg)
    s.skin_ita_deg = c.skin_ita_deg->at(Rng::for_stream(c.seed, kStreamTone, static_cast<std::uint64_t>(s.identity)).uniform());
  {
    Rng eyes = Rng::for_stream(c.seed, kStreamEyes, static_cast<std::uint64_t>(s.identity));
    s.eyes.iris_melanin = c.iris_melanin.at(eyes.uniform());
    s.eyes.pupil = c.pupil.at(eyes.uniform());
    s.eyes.seed = eyes.next();
  }
  if (c.hair.enabled) {
    Rng rng = Rng::for_stream(c.seed, kStreamHair, static_cast<std::uint64_t>(s.identity));
    SampleSpec::Hair h;
    h.length_mm = c.hair.length_mm.at(rng.uniform());
    h.eumelanin = c.hair.eumelanin.at(rng.uniform());
    h.pheomelanin = c.hair.pheomelanin.at(rng.uniform());
    h.seed = rng.next();
    const double beard = rng.uniform(), beard_length = rng.uniform();  // drawn whether or not used
    if (beard < c.hair.beard_share) h.beard_length_mm = c.hair.beard_length_mm.at(beard_length);
    s.hair = h;
  }
  if (c.procedural.enabled) {
    // One severity per dataset identity, rounded to a level so that identities share builds.
    Rng rng = Rng::for_stream(c.seed, kStreamSeverity, static_cast<std::uint64_t>(s.identity));
    s.severity = c.procedural.severity.at(rng.uniform());
    if (c.procedural.levels >= 2) {
      s.severity_level = static_cast<int>(std::lround(s.severity * (c.procedural.levels - 1)));
      s.severity = static_cast<double>(s.severity_level) / (c.procedural.levels - 1);
    }
  }
  if (c.tension.any()) {
    // One draw per dataset identity (all its samples share it) or per sample; every key takes its
    // uniform variate in a fixed order, drawn or not, so adding a key changes no other.
    const DatasetTension& t = c.tension;
    const std::int64_t key = t.draw == DatasetTension::Draw::identity ? s.identity : index;
    Rng rng = Rng::for_stream(c.seed, kStreamTension, static_cast<std::uint64_t>(key));
    const double u_strength = rng.uniform(), u_scale = rng.uniform(), u_bias = rng.uniform();
    const double u_stretch = rng.uniform(), u_compress = rng.uniform();
    if (t.strength) s.tension.strength = t.strength->at(u_strength);
    if (t.strength_scale) s.strength_scale = t.strength_scale->at(u_scale);
    if (t.bias) s.tension.bias = t.bias->at(u_bias);
    if (t.stretch_iterations) s.tension.stretch_iterations = static_cast<int>(t.stretch_iterations->at(u_stretch));
    if (t.compress_iterations) s.tension.compress_iterations = static_cast<int>(t.compress_iterations->at(u_compress));
    if (t.threshold) s.tension.threshold = *t.threshold;
    if (t.propagation) s.tension.propagation = *t.propagation;
  }
  return s;
}

// ---- generation -----------------------------------------------------------------------------------

namespace {

struct IdentityRenderer {
  FaceRenderer renderer;
  MatrixX3fR neutral;  ///< the identity's rest positions: its texture source's, or its drawn shape
  std::string name;
  bool has_tension = false;  ///< its manifest records tension settings (or procedural maps were built)
  TensionOptions tension;    ///< the recorded ones (the add-on's defaults without)
  bool procedural = false;   ///< its wrinkle maps were built here from procedural creases
  /// "skin_tone": the ITA its albedo maps were carried to, the source's, the neutral map's after the
  /// transform (over the reference skin), and the per-channel linear factors.
  double target_ita = 0, source_ita = 0, toned_ita = 0;
  Eigen::Vector3f tone_factors = Eigen::Vector3f::Ones();
  /// Where its maps come from: the source's neutral maps, and its wrinkle maps ("generated" when
  /// built here from procedural creases; "none" when it has none).
  std::string neutral_origin = "scanned", wrinkle_origin = "none";
};

// Things built once and shared by the jobs: the first job that asks builds, the others wait for it;
// the most recent `keep` are kept.
template <typename K, typename V>
class BuildCache {
public:
  explicit BuildCache(std::size_t keep) : keep_(keep) {}
  void set_keep(std::size_t keep) { keep_ = keep; }
  std::shared_ptr<const V> get(const K& key, const std::function<std::shared_ptr<const V>()>& build) {
    std::promise<std::shared_ptr<const V>> promise;
    std::shared_future<std::shared_ptr<const V>> future;
    bool building = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = items_.find(key);
      if (it != items_.end()) {
        future = it->second;
      } else {
        future = promise.get_future().share();
        items_[key] = future;
        order_.push_back(key);
        while (order_.size() > keep_) {
          items_.erase(order_.front());
          order_.erase(order_.begin());
        }
        building = true;
      }
    }
    if (building) {
      try {
        promise.set_value(build());
      } catch (...) {
        promise.set_exception(std::current_exception());
        std::lock_guard<std::mutex> lock(mutex_);
        items_.erase(key);
      }
    }
    return future.get();
  }

private:
  std::mutex mutex_;
  std::map<K, std::shared_future<std::shared_ptr<const V>>> items_;
  std::vector<K> order_;
  std::size_t keep_;
};

// A library entry as the renderers use it: its maps, procedural ones built in when configured.
struct TextureSource {
  Identity identity;
  bool procedural = false;  ///< its wrinkle maps were built here from procedural creases
  std::vector<float> skin_weights;  ///< "skin_tone": the reference skin per texel of the albedo maps
  double skin_ita = 0;              ///< "skin_tone": the ITA of its neutral albedo over that skin
};

struct Shared {
  const DatasetConfig& config;
  FaceModel model;
  std::vector<Index> ibug68;
  std::vector<Environment> environments;  // built once each (pixels and sampling tables); with() per sample
  std::vector<std::string> capture_sources;
  std::unique_ptr<SampleDrawer> drawer;
  std::optional<std::vector<Index>> vertex_mask;  ///< wrinkles.vertex_mask, read once

  // wrinkles.procedural: the expressions' weights on `procedural_model` (the model with their shapes)
  FaceModel procedural_model;
  std::vector<std::string> procedural_names;
  std::vector<VectorXf> procedural_weights;

  // Texture sources, once per (library entry, severity key); identity renderers, once per (library
  // entry, severity key, dataset identity: -1 when the shape is the source's own).
  using SourceKey = std::pair<std::size_t, std::int64_t>;
  using RendererKey = std::tuple<std::size_t, std::int64_t, std::int64_t>;
  BuildCache<SourceKey, TextureSource> sources{4};
  BuildCache<RendererKey, IdentityRenderer> renderers{4};

  explicit Shared(const DatasetConfig& c) : config(c) {}

  // Procedural builds differ per severity: one per level, or per identity without levels.
  std::int64_t severity_key(const SampleSpec& spec) const {
    return !config.procedural.enabled ? -1 : spec.severity_level >= 0 ? spec.severity_level : spec.identity;
  }

  std::shared_ptr<const TextureSource> source(const SampleSpec& spec) {
    const std::size_t entry = spec.library_entry;
    const SourceKey key{entry, severity_key(spec)};
    return sources.get(key, [&]() -> std::shared_ptr<const TextureSource> {
      // Jobs that need different identities read them at the same time (image reads touch nothing
      // process-wide: io/image_io.h).
      auto src = std::make_shared<TextureSource>();
      Identity& id = src->identity;
      id = load_identity(config.identities[entry]);
      if (config.procedural.enabled && !id.has_wrinkle_maps) {
        // Procedural creases at this identity's severity, built in memory (docs/procedural.md), on
        // the source's own neutral: its maps are in UV space, worn by any shape of the topology.
        require(procedural_model.vertex_count() == id.neutral.vertex_count(),
                "identities[" + std::to_string(entry) + "]: " + std::to_string(id.neutral.vertex_count()) +
                    " vertices; the model has " + std::to_string(procedural_model.vertex_count()) +
                    " (wrinkles.procedural needs identities in the model's topology)");
        FaceRegionOptions fr;
        fr.materials = id.uv_materials;
        const FaceRegions regions = face_regions(id.neutral, ibug68, fr);
        std::vector<MatrixX3fR> meshes;
        const VectorXf beta = VectorXf::Zero(procedural_model.identity_count());
        for (const VectorXf& w : procedural_weights) meshes.push_back(procedural_model.apply_to(id.neutral.positions, beta, w));
        ProceduralMapsOptions po;
        po.furrows.severity = spec.severity;
        po.furrows.seed = Rng::for_stream(config.seed, kStreamSeverity, (static_cast<std::uint64_t>(entry) << 32) ^
                                                                            static_cast<std::uint64_t>(key.second + 1))
                              .next();
        po.furrows.texels.materials = id.uv_materials;
        const ProceduralMaps built = build_procedural_maps(id.neutral, id.maps.albedo_neutral, id.maps.displacement_neutral,
                                                           procedural_names, meshes, &regions, po);
        id.maps = built.maps;
        id.has_tension = true;
        id.tension = built.tension;
        src->procedural = true;
      }
      if (config.skin_ita_deg) {
        FaceRegionOptions fr;
        fr.materials = id.uv_materials;
        src->skin_weights = skin_reference_weights(id.neutral, face_regions(id.neutral, ibug68, fr), id.maps.albedo_neutral.width,
                                                   id.maps.albedo_neutral.height, id.uv_materials);
        src->skin_ita = individual_typology_angle(mean_skin_lab(id.maps.albedo_neutral, src->skin_weights));
      }
      return src;
    });
  }

  std::shared_ptr<const IdentityRenderer> renderer(const SampleSpec& spec) {
    const bool drawn = config.shape.source == DatasetShape::Source::model;
    // Drawn shapes and drawn tones are the identity's own; otherwise renderers are shared per source.
    const RendererKey key{spec.library_entry, severity_key(spec),
                          drawn || spec.skin_ita_deg || spec.hair ? spec.identity : -1};
    return renderers.get(key, [&]() -> std::shared_ptr<const IdentityRenderer> {
      const std::shared_ptr<const TextureSource> src = source(spec);
      const Identity& id = src->identity;
      Mesh neutral = id.neutral;
      if (drawn) {
        // The drawn shape wears the source's maps in UV space (the source's displacement stays as detail).
        require(model.vertex_count() == neutral.vertex_count(),
                "shape: model " + config.model + " has " + std::to_string(model.vertex_count()) + " vertices; identity " +
                    config.identities[spec.library_entry] + " has " + std::to_string(neutral.vertex_count()));
        neutral.positions = model.evaluate(spec.shape, VectorXf::Zero(model.expression_count()));
      }
      FaceRendererOptions o;
      o.subdivision_level = config.subdivision;
      o.max_auto_level = config.max_level;
      o.bump = config.bump;
      o.pixels_per_edge = config.pixels_per_edge;
      o.meso = config.meso;
      if (spec.hair) {
        o.hair = true;
        o.groom.seed = spec.hair->seed;
        o.groom.scalp.enabled = spec.hair->length_mm > 0 && config.hair.strands > 0;
        o.groom.scalp.length_mm = std::max(spec.hair->length_mm, 1.0);
        o.groom.scalp.strands = config.hair.strands;
        o.groom.scalp.material.eumelanin = spec.hair->eumelanin;
        o.groom.scalp.material.pheomelanin = spec.hair->pheomelanin;
        o.groom.brows.enabled = config.hair.brows;
        o.groom.brows.material.eumelanin = 0.9 * spec.hair->eumelanin;
        o.groom.brows.material.pheomelanin = spec.hair->pheomelanin;
        o.groom.lashes.enabled = config.hair.lashes;
        o.groom.lashes.material.eumelanin = std::max(spec.hair->eumelanin, 4.0);
        o.groom.beard.enabled = spec.hair->beard_length_mm > 0;
        o.groom.beard.length_mm = std::max(spec.hair->beard_length_mm, 0.1);
        o.groom.beard.material.eumelanin = spec.hair->eumelanin;
        o.groom.beard.material.pheomelanin = spec.hair->pheomelanin;
      }
      o.uv_materials = id.uv_materials;
      o.landmark_vertices = ibug68;
      o.synthesis.tension = id.tension;
      WrinkleMaps maps = id.maps;
      double target_ita = 0, source_ita = 0, toned_ita = 0;
      Eigen::Vector3f factors = Eigen::Vector3f::Ones();
      if (spec.skin_ita_deg) {
        // The three albedo maps carried to the identity's tone by the same factors (texture/skin_tone.h).
        target_ita = *spec.skin_ita_deg;
        source_ita = src->skin_ita;
        factors = skin_tone_factors(id.maps.albedo_neutral, src->skin_weights, skin_lab_for_ita(target_ita));
        for (ImageF* a : {&maps.albedo_neutral, &maps.albedo_compressed, &maps.albedo_expanded})
          if (!a->empty()) *a = apply_skin_tone(*a, factors);
        toned_ita = individual_typology_angle(mean_skin_lab(maps.albedo_neutral, src->skin_weights));
      }
      auto r = std::make_shared<IdentityRenderer>(
          IdentityRenderer{FaceRenderer(neutral, maps, o), neutral.positions, id.name, id.has_tension, id.tension});
      r->procedural = src->procedural;
      r->neutral_origin = map_origin_name(id.neutral_origin);
      r->wrinkle_origin = src->procedural ? "generated" : id.has_wrinkle_maps ? map_origin_name(id.wrinkle_origin) : "none";
      r->target_ita = target_ita;
      r->source_ita = source_ita;
      r->toned_ita = toned_ita;
      r->tone_factors = factors;
      return r;
    });
  }
};

void remove_sample_files(const fs::path& dir, std::int64_t index) {
  for (const std::string& f : sample_files(index)) fs::remove(dir / f);
}

// Renders sample `index` into every variant folder; `_meta.json` is written last in each.
void render_sample(Shared& sh, const fs::path& out, const std::vector<std::string>& variants, std::int64_t index) {
  const DatasetConfig& c = sh.config;
  const SampleSpec s = sh.drawer->draw(index);
  const std::shared_ptr<const IdentityRenderer> identity = sh.renderer(s);
  const FaceRenderer* renderer = &identity->renderer;
  // the identity's own neutral plus the model's offsets for the expression
  require(sh.model.vertex_count() == identity->neutral.rows(),
          "model " + c.model + " has " + std::to_string(sh.model.vertex_count()) + " vertices; identity " +
              c.identities[s.library_entry] + " has " + std::to_string(identity->neutral.rows()));
  const MatrixX3fR positions =
      sh.model.apply_to(identity->neutral, VectorXf::Zero(sh.model.identity_count()), s.expression);

  const Environment env = sh.environments[s.environment].with(static_cast<float>(s.env_strength), s.env_rotation_deg);
  RenderOptions ro;
  ro.min_samples = c.min_spp;
  ro.max_samples = c.spp;
  ro.noise_target = c.noise;
  ro.max_bounces = c.bounces;
  ro.seed = s.render_seed;

  FaceView view;
  // The wrinkles' tension: the identity's recorded settings, with the config's drawn keys.
  TensionOverrides overrides = s.tension;
  if (sh.vertex_mask) overrides.vertex_mask = *sh.vertex_mask;
  std::vector<std::string> overridden = overrides.keys();
  TensionOptions tension = apply_overrides(identity->tension, overrides);
  if (s.strength_scale) {
    tension.strength *= *s.strength_scale;
    overridden.push_back("strength_scale");
  }
  if (!overridden.empty()) view.tension = tension;
  json wrinkles = {{"tension", json::parse(tension_record_json(identity->has_tension ? &identity->tension : nullptr,
                                                                 tension, overridden))}};
  if (s.strength_scale) wrinkles["strength_scale"] = *s.strength_scale;
  if (c.tension.any()) wrinkles["drawn_per"] = c.tension.draw == DatasetTension::Draw::identity ? "identity" : "sample";
  if (identity->procedural) {
    wrinkles["procedural"] = {{"severity", s.severity}, {"level", s.severity_level}, {"levels", c.procedural.levels},
                              {"expressions", sh.procedural_names},
                              {"made", "procedural creases, GENERATED (docs/procedural.md), built per identity and severity"}};
  }
  view.head_rotation = rotation_matrix(s.pose);
  view.eyes = s.eyes;
  view.width = view.height = c.size;
  view.fov_x_deg = s.fov_deg;
  view.fill = s.fill;
  // Every variant is seen by the camera that frames the full-wrinkle face: the framing follows the
  // displaced landmarks, and a controlled comparison must not move the camera (by ~1e-6 units).
  std::optional<Camera> camera;
  for (const std::string& variant : variants) {
    const fs::path dir = variant.empty() ? out : out / variant;
    view.ablation = variant.empty() ? c.ablation : parse_ablation(variant);
    if (!camera) {
      FaceView full = view;
      full.ablation = Ablation::full;
      camera = view.ablation == Ablation::full ? std::nullopt : std::optional<Camera>(renderer->prepare(positions, full).camera);
    }
    PreparedFace prepared = renderer->prepare(positions, view);
    if (camera) prepared.camera = *camera;
    else camera = prepared.camera;
    const RenderedFace r = renderer->render(prepared, env, ro);
    const std::vector<std::string> files = sample_files(index);

    write_image(dir / files[0], to_srgb8(r.image.color, false), Overwrite::allow);
    write_image(dir / files[1], r.image.segmentation, Overwrite::allow);
    write_file_atomically(dir / files[2], Overwrite::allow, [&](std::ostream& o) {
      char line[96];
      for (Index k = 0; k < r.landmarks.pixels.rows(); ++k) {
        std::snprintf(line, sizeof line, "%.3f %.3f\n", r.landmarks.pixels(k, 0), r.landmarks.pixels(k, 1));
        o << line;
      }
    });
    write_image(dir / files[3], normals_to_rgb8(r.image.normals, r.image.segmentation), Overwrite::allow);
    write_image(dir / files[4], r.image.normals, PixelFormat::float32, Overwrite::allow);
    write_image(dir / files[5], r.image.depth, PixelFormat::float32, Overwrite::allow);
    {
      std::vector<float> d(static_cast<std::size_t>(r.dense.pixels.rows()) * 3);
      for (Index k = 0; k < r.dense.pixels.rows(); ++k) {
        d[3 * k] = static_cast<float>(r.dense.pixels(k, 0));
        d[3 * k + 1] = static_cast<float>(r.dense.pixels(k, 1));
        d[3 * k + 2] = r.dense.visible[k] ? 1.0f : 0.0f;
      }
      write_npy(dir / files[6], d, static_cast<std::size_t>(r.dense.pixels.rows()), 3, Overwrite::allow);
    }
    json j;
    j["furrow_dataset_sample"] = 1;
    j["index"] = index;
    j["variant"] = variant.empty() ? ablation_name(c.ablation) : variant;
    j["wrinkles"] = wrinkles;
    j["wrinkles"]["ablation"] = ablation_name(view.ablation);
    j["identity"] = {{"number", s.identity}, {"library_entry", s.library_entry},
                     {"name", identity->name}, {"dir", c.identities[s.library_entry]}};
    j["identity"]["maps"] = {{"neutral", identity->neutral_origin}, {"wrinkles", identity->wrinkle_origin}};
    if (s.skin_ita_deg) j["identity"]["maps"]["albedo_tone"] = "generated: carried from the source's albedo";
    if (c.shape.source == DatasetShape::Source::model) {
      j["identity"]["shape"] = {{"source", "model"}, {"model", sh.model.source},
                                {"coefficients", std::vector<float>(s.shape.data(), s.shape.data() + s.shape.size())}};
      j["identity"]["texture_source"] = "library entry drawn per identity (its maps in UV space on the drawn shape)";
    } else {
      j["identity"]["shape"] = {{"source", "library"}};
    }
    if (s.skin_ita_deg) {
      j["identity"]["skin_tone"] = {
          {"target_ita_deg", identity->target_ita}, {"source_ita_deg", identity->source_ita},
          {"ita_deg", identity->toned_ita},
          {"linear_factors", {identity->tone_factors[0], identity->tone_factors[1], identity->tone_factors[2]}},
          {"made", "GENERATED: the texture source's albedo maps carried to this tone (texture/skin_tone.h)"}};
    }
    json expr = {{"source", c.expression_source == DatasetConfig::ExpressionSource::prior ? "prior" : "capture"},
                 {"coefficients", std::vector<float>(s.expression.data(), s.expression.data() + s.expression.size())},
                 {"names", sh.model.expression_names()}};
    if (s.capture_frame >= 0) expr["capture"] = {{"file", c.captures[s.capture]}, {"frame", s.capture_frame}};
    j["expression"] = expr;
    j["head_pose"] = {{"yaw_deg", s.pose.yaw_deg}, {"pitch_deg", s.pose.pitch_deg}, {"roll_deg", s.pose.roll_deg},
                      {"rotation", matrix_json(view.head_rotation)},
                      {"pivot", {prepared.pivot.x(), prepared.pivot.y(), prepared.pivot.z()}}};
    j["camera"] = {{"K", matrix_json(prepared.camera.intrinsics())},
                   {"world_to_camera", matrix_json(prepared.camera.world_to_camera())},
                   {"resolution", {prepared.camera.width, prepared.camera.height}},
                   {"fov_x_deg", s.fov_deg}, {"fill", s.fill},
                   {"convention", "OpenCV: x right, y down, z forward; pixel (i, j) spans [i, i+1) x [j, j+1)"}};
    j["environment"] = {{"name", c.environments[s.environment]}, {"rotation_deg", s.env_rotation_deg},
                        {"strength", s.env_strength}};
    j["render"] = {{"seed", s.render_seed}, {"max_samples", c.spp}, {"min_samples", c.min_spp},
                   {"noise_target", c.noise}, {"max_bounces", c.bounces}, {"mean_samples", r.image.mean_samples},
                   {"nonfinite_samples", r.image.nonfinite_samples}};
    j["geometry"] = {{"subdivision_level", prepared.subdivision_level},
                     {"eyelid_vertices_moved", prepared.eyelid_vertices_moved},
                     {"eyelid_vertices_closed", prepared.eyelid_vertices_closed},
                     {"bump", c.bump}};
    if (c.subdivision < 0) j["geometry"]["edge_pixels"] = prepared.edge_pixels;
    j["geometry"]["meso"] = prepared.meso;
    if (c.bump && c.subdivision < 0) j["geometry"]["pixels_per_edge"] = c.pixels_per_edge;
    json pts = json::array();
    for (Index k = 0; k < r.landmarks.pixels.rows(); ++k)
      pts.push_back({{"x", r.landmarks.pixels(k, 0)}, {"y", r.landmarks.pixels(k, 1)}, {"visible", r.landmarks.visible[k] != 0},
                     {"vertex", k < static_cast<Index>(prepared.sparse_vertices.size()) ? prepared.sparse_vertices[k] : -1}});
    j["landmarks"] = {{"order", "68 iBUG (0-based), then right and left pupil"}, {"points", pts}};
    j["eyes"] = {{"iris_melanin", s.eyes.iris_melanin}, {"pupil", s.eyes.pupil}, {"seed", s.eyes.seed},
                 {"cornea_ior", FaceMaterialOptions{}.cornea_ior}, {"origin", "generated, drawn per identity"}};
    if (s.hair) {
      const Groom& g = identity->renderer.groom();
      j["hair"] = {{"scalp_strands", g.scalp_count()}, {"lashes", g.lash_count()}, {"brows", g.brow_count()},
                   {"beard_strands", g.beard_count()}, {"beard_length_mm", s.hair->beard_length_mm},
                   {"length_mm", g.scalp_count() > 0 ? s.hair->length_mm : 0.0}, {"eumelanin", s.hair->eumelanin},
                   {"pheomelanin", s.hair->pheomelanin}, {"seed", s.hair->seed},
                   {"bsdf", "Chiang et al. 2016 (Principled Hair, melanin)"}, {"origin", "generated, drawn per identity"}};
    }
    json classes = json::object();
    for (SegmentClass c : face_segment_classes()) classes[std::to_string(static_cast<int>(c))] = segment_class_name(c);
    if (s.hair && identity->renderer.groom().scalp_count() > 0) classes["13"] = segment_class_name(SegmentClass::hair);
    if (s.hair && identity->renderer.groom().beard_count() > 0) classes["14"] = segment_class_name(SegmentClass::beard);
    j["segmentation_classes"] = classes;
    j["files"] = files;
    write_file_atomically(dir / files[7], Overwrite::allow, [&](std::ostream& o) {
      o << j.dump(1, ' ', false, json::error_handler_t::replace) << "\n";
    });
  }
}

std::string shard_marker(const ShardSpec& s) { return std::to_string(s.index) + "-of-" + std::to_string(s.count) + ".done"; }

}  // namespace

GenerateResult generate_dataset(const DatasetConfig& config, const fs::path& out, const GenerateOptions& options) {
  require(options.jobs >= 1 && options.jobs <= 1024, "--jobs must be 1 to 1024");
  require(options.shard.count >= 1 && options.shard.index >= 0 && options.shard.index < options.shard.count,
          "--shard: expected I/N with 0 <= I < N");
  const std::vector<std::string> variants = dataset_variants(options.ablation_pairs);

  // --- everything the samples need, checked before any is rendered ---
  for (std::size_t k = 0; k < config.identities.size(); ++k) {
    const fs::path m = fs::path(config.identities[k]) / "identity.json";
    if (!fs::exists(m)) throw InvalidInput("identities[" + std::to_string(k) + "]: " + m.string() + " does not exist");
    parse_identity_manifest(read_all(m), m.string());
  }
  for (std::size_t k = 0; k < config.environments.size(); ++k) {
    const fs::path p = environment_path(config.environments[k]);
    if (!fs::exists(p))
      throw InvalidInput("lighting.environments[" + std::to_string(k) + "]: " + p.string() +
                         " does not exist (a name in " + kStudiolights + " or an .exr/.hdr path)");
  }
  if (!fs::exists(config.model)) throw InvalidInput("model: " + config.model + " does not exist");
  for (std::size_t k = 0; k < config.captures.size(); ++k)
    if (!fs::exists(config.captures[k]))
      throw InvalidInput("expression.captures[" + std::to_string(k) + "]: " + config.captures[k] + " does not exist");
  if (out.has_parent_path() && !out.parent_path().empty() && !fs::is_directory(out.parent_path()))
    throw IoError("--out " + out.string() + ": the folder " + out.parent_path().string() + " does not exist");

  Shared sh(config);
  sh.model = load_model(config);
  require(config.shape.source != DatasetShape::Source::model || sh.model.identity_count() > 0,
          "shape.source: \"model\" draws each identity's shape from the model's identity modes; model " +
              config.model + " has none (ICT-FaceKit: its identityNNN.obj, or shape.identity_modes)");
  {
    const std::string lm = config.landmarks.empty() ? (fs::path(config.model) / "vertex_indices.json").string() : config.landmarks;
    if (!fs::exists(lm)) throw InvalidInput("landmarks: " + lm + " does not exist (give \"landmarks\" in the config)");
    sh.ibug68 = read_vertex_mask(lm, "idx_to_landmark_verts");
    require(sh.ibug68.size() == 68, "landmarks: " + lm + " has " + std::to_string(sh.ibug68.size()) +
                                        " idx_to_landmark_verts; expected the 68 iBUG points");
  }
  std::vector<MatrixXfR> captures;
  for (const std::string& cap : config.captures) {
    const WeightAnimation a = read_weight_animation(cap);
    const ExpressionMapping m = map_expressions(a.names, sh.model.expression_names());
    MatrixXfR w(a.weights.rows(), sh.model.expression_count());
    for (Index f = 0; f < a.weights.rows(); ++f) w.row(f) = m.apply(a.weights.row(f).transpose()).transpose();
    captures.push_back(std::move(w));
  }
  sh.drawer = std::make_unique<SampleDrawer>(config, sh.model.expression_names(), std::move(captures),
                                             config.shape.source == DatasetShape::Source::model ? sh.model.identity_count() : 0);
  if (config.procedural.enabled) {
    sh.procedural_names = config.procedural.expressions.empty() ? default_procedural_expressions() : config.procedural.expressions;
    std::vector<std::string> shapes;
    for (const std::string& e : sh.procedural_names) {
      std::stringstream in(e);
      for (std::string n; std::getline(in, n, '+');) {
        require(!n.empty(), "wrinkles.procedural.expressions: '" + e + "' has an empty shape name");
        if (std::find(shapes.begin(), shapes.end(), n) == shapes.end()) shapes.push_back(n);
      }
    }
    const fs::path p(config.model);
    if (fs::is_directory(p) && fs::exists(p / "generic_neutral_mesh.obj")) {
      IctModelOptions o;
      o.identity_modes = 0;
      o.expressions = shapes;
      sh.procedural_model = read_ict_face_model(p, o);
    } else {
      sh.procedural_model = read_face_model(p);
    }
    for (const std::string& e : sh.procedural_names) {
      VectorXf w = VectorXf::Zero(sh.procedural_model.expression_count());
      std::stringstream in(e);
      for (std::string n; std::getline(in, n, '+');) {
        try {
          w(sh.procedural_model.find_expression(n)) += 1.0f;
        } catch (const InvalidInput& err) {
          throw InvalidInput(std::string("wrinkles.procedural.expressions: ") + err.what());
        }
      }
      sh.procedural_weights.push_back(std::move(w));
    }
  }
  if (!config.tension.vertex_mask.empty()) {
    if (!fs::exists(config.tension.vertex_mask))
      throw InvalidInput("wrinkles.vertex_mask: " + config.tension.vertex_mask + " does not exist");
    try {
      sh.vertex_mask = read_vertex_mask(config.tension.vertex_mask);
    } catch (const InvalidInput& e) {
      throw InvalidInput(std::string("wrinkles.vertex_mask: ") + e.what());
    }
    for (std::size_t k = 0; k < sh.vertex_mask->size(); ++k)
      if ((*sh.vertex_mask)[k] < 0 || (*sh.vertex_mask)[k] >= sh.model.vertex_count())
        throw InvalidInput("wrinkles.vertex_mask: entry " + std::to_string(k) + " is vertex " +
                           std::to_string((*sh.vertex_mask)[k]) + "; the model has " +
                           std::to_string(sh.model.vertex_count()) + " vertices");
  }
  for (const std::string& e : config.environments) {
    ImageF map = read_image_float(environment_path(e)).image;
    map.color_space = ColorSpace::linear;
    sh.environments.emplace_back(map);
  }

  // --- the folder: new, or this config's ---
  if (options.force && fs::exists(fs::symlink_status(out))) remove_dataset_dir(out);
  if (fs::exists(out) && !fs::is_directory(out)) throw IoError("--out " + out.string() + " exists and is not a folder");
  if (fs::is_directory(out) && !fs::exists(out / "dataset.json")) {
    // a folder that is not (yet) a dataset: only another shard's first moments may be in it
    for (const auto& e : fs::directory_iterator(out))
      if (e.path().filename().string().rfind("dataset.json.tmp-", 0) != 0)
        throw IoError("--out " + out.string() + " exists and is not a furrow dataset (no dataset.json); "
                      "give a new folder, or --force to replace it");
  }
  fs::create_directories(out);
  const std::string dataset_text = dataset_json_text(config, options.ablation_pairs);
  if (fs::exists(out / "dataset.json")) {
    if (read_all(out / "dataset.json") != dataset_text)
      throw InvalidInput("--out " + out.string() + " holds a dataset of another config (its dataset.json differs); "
                         "give another folder, or --force to start over");
  } else {
    write_file_atomically(out / "dataset.json", Overwrite::allow, [&](std::ostream& o) { o << dataset_text; });
  }
  for (const std::string& v : variants)
    if (!v.empty()) fs::create_directories(out / v);

  // --- resume: finished samples stay; partial ones and this shard's temporaries go ---
  const auto [lo, hi] = shard_range(config.count, options.shard);
  std::vector<std::int64_t> todo;
  GenerateResult result;
  for (const std::string& v : variants) {
    const fs::path dir = v.empty() ? out : out / v;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      const std::int64_t k = sample_of(name);
      const bool mine = k >= lo && k < hi;
      const bool top_level_temporary = k < 0 && is_temporary(name) && options.shard.count == 1;
      if ((mine && is_temporary(name)) || top_level_temporary) fs::remove(e.path());
    }
  }
  if (fs::is_directory(out / "shards"))
    for (const auto& e : fs::directory_iterator(out / "shards"))
      if (is_temporary(e.path().filename().string()) && options.shard.count == 1) fs::remove(e.path());
  for (std::int64_t i = lo; i < hi; ++i) {
    bool finished = true;
    for (const std::string& v : variants) {
      const fs::path dir = v.empty() ? out : out / v;
      if (!fs::exists(dir / sample_files(i).back())) finished = false;
    }
    if (finished) {
      ++result.skipped;
    } else {
      for (const std::string& v : variants) remove_sample_files(v.empty() ? out : out / v, i);
      todo.push_back(i);
    }
  }

  // --- render: `jobs` samples at once, each in its own arena ---
  const int cores = std::max(1, tbb::info::default_concurrency());
  const int jobs = static_cast<int>(std::min<std::int64_t>(options.jobs, std::max<std::size_t>(todo.size(), 1)));
  sh.sources.set_keep(static_cast<std::size_t>(2 * jobs + 2));
  sh.renderers.set_keep(static_cast<std::size_t>(2 * jobs + 2));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex progress_mutex;
  DatasetProgress progress;
  progress.total = static_cast<std::int64_t>(todo.size());
  progress.skipped = result.skipped;
  const auto t0 = std::chrono::steady_clock::now();
  if (options.progress) options.progress(progress);
  auto worker = [&] {
    tbb::task_arena arena(std::max(1, cores / jobs));
    while (!failed) {
      const std::size_t k = next++;
      if (k >= todo.size()) return;
      try {
        arena.execute([&] { render_sample(sh, out, variants, todo[k]); });
      } catch (...) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        if (!failed.exchange(true)) error = std::current_exception();
        return;
      }
      std::lock_guard<std::mutex> lock(progress_mutex);
      ++progress.done;
      progress.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (options.progress) options.progress(progress);
    }
  };
  if (jobs == 1) {
    worker();
  } else {
    std::vector<std::thread> threads;
    for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
    for (std::thread& t : threads) t.join();
  }
  if (error) std::rethrow_exception(error);
  result.rendered = progress.done;
  {
    // What the shard shows: its distinct identities and the texture sources they wear.
    std::set<std::int64_t> identities;
    std::set<std::size_t> sources;
    for (std::int64_t i = lo; i < hi; ++i)
      if (const std::int64_t id = sh.drawer->identity_of(i); identities.insert(id).second)
        sources.insert(sh.drawer->texture_source_of(id));
    result.identities = static_cast<std::int64_t>(identities.size());
    result.texture_sources = static_cast<std::int64_t>(sources.size());
  }

  // --- this shard is done; the last one to finish writes the manifest ---
  if (!fs::exists(out / "manifest.json") || result.rendered > 0) {
    if (options.shard.count > 1) {
      fs::create_directories(out / "shards");
      write_file_atomically(out / "shards" / shard_marker(options.shard), Overwrite::allow,
                            [&](std::ostream& o) { o << lo << " " << hi << "\n"; });
    }
    bool all = true;
    for (std::int64_t s = 0; s < options.shard.count && options.shard.count > 1; ++s)
      if (!fs::exists(out / "shards" / shard_marker({s, options.shard.count}))) all = false;
    if (all) {
      write_manifest(out);
      result.manifest_written = true;
    }
  }
  return result;
}

void write_manifest(const fs::path& dir) {
  const json d = json::parse(read_all(dir / "dataset.json"));
  const DatasetConfig c = parse_dataset_config(d.at("config").dump(), (dir / "dataset.json").string());
  const std::vector<std::string> variants = d.at("variants").get<std::vector<std::string>>();
  json samples = json::array();
  for (std::int64_t i = 0; i < c.count; ++i) {
    json files = json::array();
    for (const std::string& v : variants) {
      const fs::path sub = v.empty() ? dir : dir / v;
      if (!fs::exists(sub / sample_files(i).back()))
        throw InvalidInput(dir.string() + ": sample " + id6(i) + (v.empty() ? "" : " (" + v + ")") +
                           " is not finished; run its shard again");
      for (const std::string& f : sample_files(i)) {
        const fs::path p = sub / f;
        files.push_back({{"file", v.empty() ? f : v + "/" + f}, {"bytes", fs::file_size(p)}, {"fnv1a64", file_fnv1a64(p)}});
      }
    }
    samples.push_back({{"id", i}, {"files", files}});
  }
  json m;
  m["furrow_dataset_manifest"] = 1;
  m["count"] = c.count;
  m["seed"] = c.seed;
  m["variants"] = variants;
  m["dataset_json_fnv1a64"] = file_fnv1a64(dir / "dataset.json");
  m["samples"] = samples;
  write_file_atomically(dir / "manifest.json", Overwrite::allow, [&](std::ostream& o) { o << m.dump(1) << "\n"; });
  std::error_code ec;
  fs::remove_all(dir / "shards", ec);
}

}  // namespace furrow
