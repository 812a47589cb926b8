#pragma once
// Pieces shared by the CLI's commands: tension options, loading a rest/deformed pair, exit codes.

#include <furrow/core/atomic_file.h>
#include <furrow/core/mesh.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/mesh_io.h>
#include <furrow/io/output_dir.h>
#include <furrow/model/face_model.h>
#include <furrow/render/environment.h>
#include <furrow/render/face_render.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace furrow::cli {

/// Tension flags: --strength, --bias / --addon-bias, --stretch-iterations, --compress-iterations,
/// --threshold, --propagation, --mask. Each is optional; what an absent one means depends on the
/// command (`defaults`): the add-on's values (tension, viz, demo), the identity's recorded settings
/// (synth, render, export-blender), or the calibration (build-maps' strength).
struct TensionFlags {
  enum class Defaults { addon, identity, calibrated };
  std::optional<double> strength;
  std::optional<double> bias;
  std::optional<double> addon_bias;
  std::optional<int> stretch_iterations;
  std::optional<int> compress_iterations;
  std::optional<double> threshold;
  std::optional<std::string> propagation;
  std::string mask_path;

  void add_to(CLI::App& app, Defaults defaults = Defaults::addon);
  /// The flags that were given, the mask read from mask_path. \throws InvalidInput / IoError.
  TensionOverrides overrides() const;
  /// `base` with the given flags applied (the add-on's defaults for a default base).
  TensionOptions to_options(const TensionOptions& base = {}) const { return apply_overrides(base, overrides()); }
};

/// The shading flags of `render`, `export-blender` and `eval wrinkles`: --bump/--no-bump,
/// --pixels-per-edge, --meso/--no-meso, --meso-depth; defaults are FaceRendererOptions'.
struct SurfaceFlags {
  bool bump = FaceRendererOptions{}.bump;
  double pixels_per_edge = FaceRendererOptions{}.pixels_per_edge;
  bool meso = MesoOptions{}.enabled;
  double meso_depth = MesoOptions{}.depth_mm;
  EyeTextureParameters eyes;
  bool hair = FaceRendererOptions{}.hair;
  double lash_melanin = EyelashOptions{}.material.eumelanin;
  double brow_melanin = EyebrowOptions{}.material.eumelanin;
  double hair_melanin = ScalpHairOptions{}.material.eumelanin;
  double hair_length = ScalpHairOptions{}.length_mm;
  int hair_strands = ScalpHairOptions{}.strands;
  double beard_length = 0;
  std::uint64_t hair_seed = 0;

  void add_to(CLI::App& app);
  /// \throws InvalidInput naming the flag that is out of range (before any output is made).
  void validate() const;
  /// Sets the bump, the image's level limit and the meso options of `o`.
  void apply(FaceRendererOptions& o) const;
  /// The metadata record of the meso detail: its settings and origin when `applied`, else false.
  nlohmann::json meso_record(bool applied) const;
  /// The metadata record of the eyes' texture parameters (generated).
  nlohmann::json eyes_record() const;
  /// The metadata record of the lashes and brows (generated): false without --hair.
  nlohmann::json hair_record(const Groom& groom) const;
};

/// `--subdivision`: "auto" (-1) or a Catmull-Clark level 0 to kMaxSubdivisionLevel.
/// \throws InvalidInput naming the text.
int parse_subdivision_level(const std::string& text);

/// Blender's CC0 studio lights, the environments `--env NAME` names.
inline constexpr const char* kStudiolights = "/usr/share/blender/datafiles/studiolights/world";

/// An environment given as a studio-light name (kStudiolights/NAME.exr) or a path (anything with an
/// extension or a '/'). \throws InvalidInput for a name that is not installed.
std::filesystem::path resolve_environment(const std::string& name);

/// The environment map at `path` (read as linear radiance), scaled and rotated about +Y by degrees.
/// \throws IoError / InvalidInput from reading it.
Environment load_environment(const std::filesystem::path& path, double strength, double rotation_deg);

/// The model's expression weights for "browInnerUp_L+browInnerUp_R": `weight` for each named shape
/// (a shape named twice gets it twice). \throws InvalidInput for an empty or unknown shape name.
VectorXf expression_weights(const FaceModel& model, const std::string& spec, float weight = 1.0f);

/// --identity-modes FILE: ICT-FaceKit's identity modes from an .npy of their positions
/// (IctModelOptions::identity_modes_file), for the commands that read a face model.
void add_identity_modes_option(CLI::App& app, std::string& file);
/// The model at `model`, its ICT-FaceKit identity modes from `identity_modes_file` when not empty.
FaceModel read_model(const std::string& model, const std::string& identity_modes_file);

/// Inputs naming a rest mesh and its deformed frame: two OBJ/glTF files, or one glTF with
/// --target NAME or --frame K.
struct FrameFlags {
  std::string rest;
  std::string deformed;
  std::string target;
  int frame = -1;
  std::string mesh_name;
  bool weld = false;
  float weld_tolerance = 0.0f;

  void add_to(CLI::App& app);
};

/// A loaded rest/deformed pair, welded when asked.
struct FramePair {
  Mesh rest;              ///< as read (split)
  MatrixX3fR deformed;    ///< #V x 3, as read
  std::string deformed_name;
  std::optional<WeldResult> weld;
};

/// Loads and checks the pair (same vertex count and faces). \throws InvalidInput / IoError.
FramePair load_frame_pair(const FrameFlags& flags);


/// Tension of the pair with `options`, welding and unwelding if the pair was welded.
TensionResult evaluate_pair(const FramePair& pair, TensionOptions options, bool verbose);

Overwrite overwrite_flag(bool force);

/// \throws IoError if `dir` may not be written (furrow/io/output_dir.h: check_output_dir with --force).
void prepare_output_dir(const std::filesystem::path& dir, bool force);

/// An output folder built under a temporary name (furrow/io/output_dir.h): commit() swaps it into
/// place, replacing an old output only as far as furrow made it, and warns on stderr if files it did
/// not make were left in the old one's aside folder; destruction without commit() removes it.
class StagedDir : public StagedOutputDir {
public:
  /// \throws IoError as check_output_dir, or if the temporary folder cannot be created.
  StagedDir(const std::filesystem::path& out, bool force);
  void commit();
};

/// A comma-separated material list ("M_Face,M_Neck") as names; empty text gives none.
std::vector<std::string> split_materials(const std::string& text);

/// Lower-case extension of a path (".csv").
std::string extension_of(const std::filesystem::path& path);

}  // namespace furrow::cli
