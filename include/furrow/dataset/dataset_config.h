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
///       "identities": ["ids/0000", "ids/0001"],          identity directories (fitted, built or grafted)
///       "model": "/data/ict-facekit/FaceXModel",           face model (furrow/io/face_model_io.h)
///       "landmarks": "vertex_indices.json",                (optional; default MODEL/vertex_indices.json)
///       "expression": {"source": "prior", "shapes": [...], "neutral_share": 0.1}
///                  or {"source": "capture", "captures": ["capture.json", ...]},
///       "wrinkles": {"ablation": "full", "subdivision": "auto", "max_level": 2},
///       "pose": {"yaw": {"sigma_deg": 20, "limit_deg": 60}, "pitch": {...}, "roll": {...}},
///       "camera": {"fov_deg": [25, 35], "fill": [0.55, 0.65]},
///       "lighting": {"environments": ["studio", "forest"], "rotation_deg": [0, 360], "strength": [0.8, 1.2]},
///       "image": {"size": 256, "spp": 64, "min_spp": 16, "noise": 0.02, "bounces": 4}
///     }
///
/// A range is a number (fixed) or `[low, high]` (uniform). Every key but "furrow_dataset", "count",
/// "identities" and "model" has a default (docs/dataset.md). Unknown keys, wrong types and impossible
/// values are rejected naming the key (`camera.fov_deg[1]`), before any file is opened.
#include <furrow/texture/wrinkle_synthesis.h>

#include <cstdint>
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

struct DatasetAngle {
  double sigma_deg = 0;
  double limit_deg = 0;
};

struct DatasetConfig {
  std::uint64_t seed = 0;
  std::int64_t count = 0;                ///< samples, >= 1
  std::int64_t samples_per_identity = 1; ///< consecutive samples sharing an identity
  std::vector<std::string> identities;   ///< identity directories, resolved against the config's folder
  std::string model;                     ///< face model path, resolved
  std::string landmarks;                 ///< JSON with idx_to_landmark_verts, resolved; empty = MODEL/vertex_indices.json

  enum class ExpressionSource { prior, capture };
  ExpressionSource expression_source = ExpressionSource::prior;
  std::vector<std::string> shapes;       ///< prior: the model's shapes to read (empty = all)
  double neutral_share = 0.0;            ///< prior: share of samples with the neutral expression
  std::vector<std::string> captures;     ///< capture: weight animations (read_weight_animation), resolved

  Ablation ablation = Ablation::full;
  int subdivision = -1;                  ///< -1 = auto
  int max_level = 2;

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
