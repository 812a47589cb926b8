#pragma once
/// \file
/// The config of a dataset (docs/dataset.md): which identities, which face model and expressions,
/// wrinkle settings, camera, lighting and image settings, how many samples, and the seed. Every sample
/// is a pure function of (config, seed, index) (furrow/dataset/dataset.h).
///
///     {
///       "furrow_dataset": 1,
///       "seed": 7,
///       "count": 100000,
///       "samples_per_identity": 5,
///       "identity_count": 20000,                         (optional; default count / samples_per_identity)
///       "identities": ["ids/0000", "ids/0001"],          identity directories (fitted, built or grafted)
///       "model": "/data/ict-facekit/FaceXModel",           face model (furrow/io/face_model_io.h)
///       "shape": {"source": "model", "identity_modes": "identity_modes_100.npy", "modes": 100,
///                 "scale": 1, "truncation": 3},           (optional; default {"source": "library"})
///       "skin_tone": {"ita_deg": [-50, 65]},              (optional; default the sources' own tones)
///       "meso": {"depth_mm": 0.2, "sigma_mm": 0.5},      (optional; default off)
///       "eyes": {"iris_melanin": [0, 1], "pupil": [0.2, 0.45]},  (optional; these defaults)
///       "hair": {"length_mm": [10, 50], "eumelanin": [0.3, 8], "pheomelanin": [0, 0.6],
///                "strands": 80000, "lashes": true, "brows": true,
///                "beard_share": 0, "beard_length_mm": [1, 10]},  (optional; default off)
///       "landmarks": "vertex_indices.json",                (optional; default MODEL/vertex_indices.json)
///       "expression": {"source": "prior", "shapes": [...], "neutral_share": 0.1}
///                  or {"source": "capture", "captures": ["capture.json", ...]},
///       "wrinkles": {"ablation": "full", "subdivision": "auto", "max_level": 2, "bump": true,
///                    "pixels_per_edge": 1.5,
///                    "strength_scale": [0.8, 1.25], "draw": "identity",   (tension keys: below)
///                    "procedural": {"severity": [0.2, 0.9], "levels": 5}},
///       "pose": {"yaw": {"sigma_deg": 20, "limit_deg": 60}, "pitch": {...}, "roll": {...}},
///       "camera": {"fov_deg": [25, 35], "fill": [0.55, 0.65]},
///       "lighting": {"environments": ["studio", "forest"], "rotation_deg": [0, 360], "strength": [0.8, 1.2]},
///       "image": {"size": 256, "spp": 64, "min_spp": 16, "noise": 0.02, "bounces": 4}
///     }
///
/// The wrinkles' tension keys (docs/dataset.md#wrinkles), each optional: absent, a sample is blended
/// with its identity's recorded settings (the ones its maps were built with). "strength" (a range,
/// replaces the identity's) or "strength_scale" (a range, multiplies it), "bias" (a range, the
/// paper's sign), "stretch_iterations" and "compress_iterations" (an integer or an integer range
/// [low, high], uniform over the integers), "threshold", "propagation" ("addon" or "morphology"),
/// "vertex_mask" (a vertex-mask file); "draw": "identity" (default: ranges are drawn once per dataset
/// identity, all its samples share them) or "sample" (drawn per sample).
///
/// A range is a number (fixed) or `[low, high]` (uniform). Every key but "furrow_dataset", "count",
/// "identities" and "model" has a default (docs/dataset.md). Unknown keys, wrong types and impossible
/// values are rejected naming the key (`camera.fov_deg[1]`), before any file is opened.
#include <furrow/geometry/tension.h>
#include <furrow/texture/meso.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <cstdint>
#include <optional>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace furrow {

/// A value drawn uniformly from [low, high] (low == high: fixed).
struct UniformRange {
  double low = 0;
  double high = 0;
  /// low + (high - low) * u for u in [0, 1).
  double at(double u) const { return low + (high - low) * u; }
};

/// An integer drawn uniformly from {low, ..., high}.
struct IntRange {
  std::int64_t low = 0;
  std::int64_t high = 0;
  /// The integer for u in [0, 1).
  std::int64_t at(double u) const {
    const std::int64_t k = low + static_cast<std::int64_t>(u * static_cast<double>(high - low + 1));
    return k > high ? high : k;
  }
};

/// The "wrinkles" keys that change the tension settings; unset = the identity's.
struct DatasetTension {
  std::optional<UniformRange> strength;
  std::optional<UniformRange> strength_scale;
  std::optional<UniformRange> bias;
  std::optional<IntRange> stretch_iterations;
  std::optional<IntRange> compress_iterations;
  std::optional<double> threshold;
  std::optional<PropagationMode> propagation;
  std::string vertex_mask;             ///< resolved path; empty = the identity's mask
  enum class Draw { identity, sample };
  Draw draw = Draw::identity;
  /// True when some key is set.
  bool any() const {
    return strength || strength_scale || bias || stretch_iterations || compress_iterations || threshold || propagation ||
           !vertex_mask.empty();
  }
};

/// "wrinkles.procedural": library identities without wrinkle maps get procedural creases
/// (docs/procedural.md) with a severity drawn per dataset identity, built in memory.
struct DatasetProcedural {
  bool enabled = false;
  UniformRange severity{0.5, 0.5};       ///< within [0, 1]
  /// Draws are rounded to this many equally spaced severities (0 and 1 included), so identities share
  /// builds: maps are built once per (library entry, level) and process. 0 = every identity its own.
  int levels = 5;
  std::vector<std::string> expressions;  ///< the model's shapes, A+B combined; empty = the default seven
};

/// "shape": where a dataset identity's head shape comes from. "library" (the default): each texture
/// source's own neutral (a fitted scan's shape). "model": drawn from the face model's identity prior
/// per dataset identity, independently of its texture source, which is drawn from the library (the
/// paper's identities: a sampled shape wearing a scanned texture in UV space).
struct DatasetShape {
  enum class Source { library, model };
  Source source = Source::library;
  std::string identity_modes;  ///< model: a float32 .npy of the model's identity modes (ICT-FaceKit), resolved; empty = the folder's
  std::int64_t modes = -1;     ///< model: the first N modes; -1 = every mode the model has
  double scale = 1.0;          ///< model: standard deviation of the coefficients
  double truncation = 3.0;     ///< model: |z| <= truncation before scaling
};

/// The seven expressions procedural maps are built from by default: brow raise, frown, squint, nose
/// wrinkle, smile, blink (both sides each) and jaw open.
const std::vector<std::string>& default_procedural_expressions();

struct DatasetAngle {
  double sigma_deg = 0;
  double limit_deg = 0;
};

struct DatasetConfig {
  std::uint64_t seed = 0;
  std::int64_t count = 0;                ///< samples, >= 1
  std::int64_t samples_per_identity = 1; ///< consecutive samples sharing an identity
  /// Distinct dataset identities: sample i shows identity (i / samples_per_identity) mod this; 0 = as
  /// many as the samples need (count / samples_per_identity, rounded up).
  std::int64_t identity_count = 0;
  std::vector<std::string> identities;   ///< identity directories, resolved against the config's folder
  std::string model;                     ///< face model path, resolved
  std::string landmarks;                 ///< JSON with idx_to_landmark_verts, resolved; empty = MODEL/vertex_indices.json
  DatasetShape shape;
  /// "skin_tone": {"ita_deg": range}: each dataset identity's texture source carried to a skin tone
  /// drawn per identity (texture/skin_tone.h), its ITA in degrees within [-70, 80]; unset = the
  /// source's own tone.
  std::optional<UniformRange> skin_ita_deg;
  /// "meso": {"enabled": true, "depth_mm": 0.2, "sigma_mm": 0.5}: meso detail from each identity's
  /// albedo in the bump (texture/meso.h; shading only, with the bump). Absent: off (MesoOptions); a
  /// "meso" section turns it on unless its "enabled" is false.
  MesoOptions meso;
  /// "eyes": {"iris_melanin": range, "pupil": range}: each dataset identity's irises, drawn per
  /// identity (texture/eye_texture.h; the pattern's seed too). Defaults: melanin [0, 1] (blue to dark
  /// brown, uniform), pupil [0.2, 0.45] of the iris radius (about 2.3 to 5.3 mm).
  UniformRange iris_melanin{0.0, 1.0};
  UniformRange pupil{0.2, 0.45};
  /// "hair": each dataset identity's scalp hair, lashes and brows (render/groom.h, generated), drawn
  /// per identity: the scalp hair's length (mm along the head; 0 = none) and melanin (the brows take
  /// 0.9 of its eumelanin, the lashes max(its eumelanin, 4)), whether it has a beard (with probability
  /// beard_share; its length drawn, its melanin the hair's), and the strands' seed. Absent: none (no
  /// strands); a "hair" section turns it on unless its "enabled" is false.
  struct Hair {
    bool enabled = false;
    UniformRange length_mm{10.0, 50.0};
    UniformRange eumelanin{0.3, 8.0};
    UniformRange pheomelanin{0.0, 0.6};
    int strands = 80000;
    bool lashes = true;
    bool brows = true;
    double beard_share = 0;                  ///< share of identities with a beard, [0, 1]
    UniformRange beard_length_mm{1.0, 10.0};  ///< drawn for those, (0, 60]
  } hair;

  enum class ExpressionSource { prior, capture };
  ExpressionSource expression_source = ExpressionSource::prior;
  std::vector<std::string> shapes;       ///< prior: the model's shapes to read (empty = all)
  double neutral_share = 0.0;            ///< prior: share of samples with the neutral expression
  std::vector<std::string> captures;     ///< capture: weight animations (read_weight_animation), resolved

  Ablation ablation = Ablation::full;
  int subdivision = -1;                  ///< -1 = auto
  int max_level = 2;
  bool bump = true;                      ///< also shade the displacement by bump (FaceRendererOptions::bump)
  double pixels_per_edge = 1.5;          ///< with the bump and "auto": the image's level limit (FaceRendererOptions)
  DatasetTension tension;
  DatasetProcedural procedural;

  DatasetAngle yaw{20, 60}, pitch{10, 30}, roll{5, 15};
  UniformRange fov_deg{30, 30};
  UniformRange fill{0.6, 0.6};

  std::vector<std::string> environments{"studio"};  ///< names in Blender's studiolights or paths, resolved
  UniformRange env_rotation_deg{0, 360};
  UniformRange env_strength{1, 1};

  std::int64_t size = 256;
  int spp = 64;
  int min_spp = 16;
  double noise = 0.02;
  int bounces = 4;
};

/// Parses and checks a config's text; `source` names it in messages; relative paths are resolved
/// against `base_dir` (the config file's folder). Opens no file.
/// \throws InvalidInput naming the key: not JSON, not an object, an unknown or missing key, a wrong
///   type, a value out of range (count < 1, size outside [16, 8192], fov outside (1, 120), ...).
DatasetConfig parse_dataset_config(std::string_view text, const std::string& source = "config.json",
                                   const std::filesystem::path& base_dir = {});

/// Reads a config file. \throws IoError if it cannot be read; InvalidInput as parse_dataset_config.
DatasetConfig read_dataset_config(const std::filesystem::path& path);

/// The config as canonical JSON text (resolved paths, every default filled in, sorted keys):
/// equal configs give equal text. parse_dataset_config of it gives the same config.
std::string canonical_json(const DatasetConfig& config);

}  // namespace furrow
