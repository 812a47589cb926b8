#pragma once
/// \file
/// Generating a dataset (docs/dataset.md): sample `i` is a pure function of (config, seed, i): its
/// identity, expression, head pose, camera, environment and render seed (describe_sample), rendered
/// with FaceRenderer and written in the Microsoft Face Synthetics layout plus furrow's extras:
///
///     DIR/dataset.json             the canonical config (canonical_json) and the variants
///     DIR/[VARIANT/]{i:06d}.png    sRGB image            {i:06d}_seg.png      segmentation (SegmentClass)
///                  {i:06d}_ldmks.txt  70 points (68 iBUG + right, left pupil), "%.3f %.3f" per line
///                  {i:06d}_normals.png / _normals.exr / _depth.exr / _dense_ldmks.npy (#V x 3: x, y, visible)
///                  {i:06d}_meta.json  written last: a sample is finished exactly when it exists
///     DIR/manifest.json            every sample's files with bytes and FNV-1a 64 hashes, once all shards are done
///     DIR/shards/I-of-N.done       while a sharded dataset is incomplete
///
/// Each file is written under a temporary name (`NAME.tmp-PID-K.EXT`) and renamed. A run skips the
/// samples of its shard whose `_meta.json` exists, deletes the other files and temporaries of its samples
/// and renders them again, so a killed run resumed with the same command ends with the files of an
/// uninterrupted one. Shard I of N holds the contiguous block of samples [I*count/N, (I+1)*count/N).
/// With ablation pairs, VARIANT is full, none, displacement and albedo: the same samples (same pose,
/// camera, lighting and render seed) with each wrinkle ablation.
#include <furrow/dataset/dataset_config.h>
#include <furrow/model/sampling.h>
#include <furrow/texture/eye_texture.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace furrow {

/// What sample `index` is: a pure function of (config, index).
struct SampleSpec {
  std::int64_t index = 0;
  /// The dataset's identity number: index / samples_per_identity, modulo identity_count when set.
  std::int64_t identity = 0;
  /// The texture source, which of config.identities: identity mod their count ("shape": "library"),
  /// or drawn uniformly per identity, independently of its shape ("shape": "model").
  std::size_t library_entry = 0;
  /// "shape": "model": the identity's shape coefficients (one per identity mode), drawn per identity
  /// from N(0, scale^2) truncated at truncation x scale; empty with "library".
  VectorXf shape;
  /// "skin_tone": the identity's drawn ITA (degrees), per dataset identity; unset without the key.
  std::optional<double> skin_ita_deg;
  /// The identity's eyes: melanin, pupil and pattern seed drawn per dataset identity ("eyes").
  EyeTextureParameters eyes;
  /// "hair": the identity's scalp hair length (mm, 0 = none), melanin and strands' seed, drawn per
  /// dataset identity; unset without the key.
  struct Hair {
    double length_mm = 0, eumelanin = 0, pheomelanin = 0;
    double beard_length_mm = 0;  ///< 0 = no beard
    std::uint64_t seed = 0;
  };
  std::optional<Hair> hair;
  VectorXf expression;              ///< prior: drawn; capture: mapped from the captured frame
  std::size_t capture = 0;          ///< capture source only: which file and frame
  std::int64_t capture_frame = -1;
  HeadPose pose;
  double fov_deg = 30, fill = 0.6;
  std::size_t environment = 0;
  double env_rotation_deg = 0, env_strength = 1;
  std::uint64_t render_seed = 0;
  /// The config's wrinkle tension keys drawn for this sample (per identity or per sample); unset
  /// members keep the identity's recorded settings. The vertex mask is not drawn (it is a file).
  TensionOverrides tension;
  std::optional<double> strength_scale;  ///< multiplies the (identity's or drawn) strength
  /// wrinkles.procedural: the identity's drawn severity (rounded to a level when levels >= 2), and
  /// the level (-1 without levels); severity < 0 when not configured.
  double severity = -1;
  int severity_level = -1;
};

struct ShardSpec {
  std::int64_t index = 0;  ///< I
  std::int64_t count = 1;  ///< N
};
/// "I/N" with 0 <= I < N. \throws InvalidInput naming the text.
ShardSpec parse_shard(const std::string& text);
/// The samples of shard I of N: [I*count/N, (I+1)*count/N).
std::pair<std::int64_t, std::int64_t> shard_range(std::int64_t count, const ShardSpec& shard);

/// The file names of sample `index` (without the variant folder); `_meta.json` is last.
std::vector<std::string> sample_files(std::int64_t index);
/// The variant folders: {""} or {"full", "none", "displacement", "albedo"}.
std::vector<std::string> dataset_variants(bool ablation_pairs);

struct DatasetProgress {
  std::int64_t done = 0;       ///< samples finished by this run
  std::int64_t total = 0;      ///< samples this run renders (the shard less those already finished)
  std::int64_t skipped = 0;    ///< samples of the shard found finished
  double seconds = 0;          ///< since rendering began
};

struct GenerateOptions {
  ShardSpec shard;
  int jobs = 1;                ///< samples rendered at once, each in its own TBB arena of cores/jobs threads
  bool ablation_pairs = false;
  bool force = false;          ///< replace DIR: only a furrow dataset, only its own files (a folder holding others is refused)
  std::function<void(const DatasetProgress&)> progress;  ///< after each sample (from one thread at a time)
};

struct GenerateResult {
  std::int64_t rendered = 0, skipped = 0;
  std::int64_t identities = 0;       ///< distinct dataset identities among this run's shard
  std::int64_t texture_sources = 0;  ///< distinct library entries (texture sources) they wear
  bool manifest_written = false;  ///< this run found every shard done and wrote manifest.json
};

/// Draws the sample (no files are read: counts come from the arguments). `expression_names` are the
/// model's shapes as read; `captures` the mapped capture frames (capture source), one matrix per file;
/// `identity_modes` the model's identity modes ("shape": "model" draws that many coefficients).
/// \throws InvalidInput for captures that do not fit the model, or "shape": "model" with no modes.
class SampleDrawer {
public:
  SampleDrawer(const DatasetConfig& config, const std::vector<std::string>& expression_names,
               std::vector<MatrixXfR> captures = {}, Index identity_modes = 0);
  SampleSpec draw(std::int64_t index) const;
  /// The dataset's identity number of sample `index`.
  std::int64_t identity_of(std::int64_t index) const;
  /// The library entry (texture source) of dataset identity `identity`: SampleSpec::library_entry.
  std::size_t texture_source_of(std::int64_t identity) const;

private:
  DatasetConfig config_;
  Index expression_count_ = 0;
  Index identity_modes_ = 0;
  FaceSampler sampler_;
  std::vector<MatrixXfR> captures_;
};

/// Generates (or resumes) shard `options.shard` of the dataset into `out`.
/// \throws InvalidInput for a missing identity, model, capture or environment (all checked before any
///   sample is rendered) or `out` holding another config's dataset; IoError on a write failure.
GenerateResult generate_dataset(const DatasetConfig& config, const std::filesystem::path& out,
                                const GenerateOptions& options);

/// Writes DIR/manifest.json from the finished samples (bytes and hashes of every file), removes
/// DIR/shards. \throws InvalidInput if a sample is unfinished; IoError.
void write_manifest(const std::filesystem::path& dir);

/// What `furrow check` finds.
struct DatasetCheck {
  std::int64_t samples = 0, complete = 0;
  std::vector<std::string> problems;  ///< one line each: "000012_seg.png: missing", ...
  bool ok() const { return problems.empty(); }
};
/// Checks a dataset folder: dataset.json, every sample's files present, images of the configured size,
/// 70 finite landmarks inside the image, metadata that names the sample, no temporary files, and
/// manifest.json (present, and every listed size and hash equal to the file's). \throws IoError if
/// DIR or its dataset.json cannot be read.
DatasetCheck check_dataset(const std::filesystem::path& dir);

/// FNV-1a 64 of a file's bytes, as 16 hex digits. \throws IoError.
std::string file_fnv1a64(const std::filesystem::path& path);

}  // namespace furrow
