#pragma once
/// \file
/// Reading blendshape face models (furrow/model/face_model.h) and captured weight animations.
///
/// Formats:
/// - **ICT-FaceKit** folder: `generic_neutral_mesh.obj` (the mean), identity modes
///   `identity000.obj`, `identity001.obj`, ... (every contiguous file from 000: the model has as
///   many modes as there are files; `../shared/data` holds 6 of upstream's 100), or all 100 from
///   an `.npy` of their positions (IctModelOptions::identity_modes_file), and the expression
///   OBJs named in `vertex_indices.json`'s `expressions` list (53), or, without that file, every
///   other OBJ of the folder in name order. All absolute meshes with the neutral's topology; cm.
/// - **glTF** (.glb / .gltf): the base mesh and its morph targets as expressions; no identity modes.
/// - **Surrey Face Model** (eos, cereal binary archives, read here without eos): `sfm_shape_*.bin`
///   (mean, orthonormal PCA basis and eigenvalues, triangles, per-vertex UVs) and optionally
///   `expression_blendshapes_*.bin` (named offsets). Identity modes are stored as
///   `basis_k * sqrt(eigenvalue_k)`, so identity coefficients are standard-normal, as for ICT. mm.

#include <furrow/io/gltf.h>
#include <furrow/model/face_model.h>

#include <filesystem>
#include <string>
#include <vector>

namespace furrow {

/// What to read from an ICT-FaceKit folder.
struct IctModelOptions {
  /// Identity modes to read: -1 reads every one (every contiguous `identityNNN.obj` from 000, or
  /// every row of `identity_modes_file`); N >= 0 reads the first N (an error when fewer exist).
  Index identity_modes = -1;
  /// A float32 `.npy` of shape (modes, #V, 3) holding each identity mode's absolute vertex positions
  /// (row k = upstream `identity{k:03d}.obj`, cm), read instead of the folder's `identityNNN.obj`:
  /// `../shared/data/ict-facekit/derived/identity_modes_100.npy` holds all 100 of upstream's modes.
  /// Empty = the OBJs.
  std::filesystem::path identity_modes_file;
  /// Expressions to read, by name; empty reads the model's full list (vertex_indices.json, else
  /// every other OBJ of the folder).
  std::vector<std::string> expressions;
};

/// Reads an ICT-FaceKit model folder (in parallel, one OBJ per task).
/// \throws InvalidInput if the neutral or a listed file is missing, a shape has another vertex
/// count or other faces than the neutral ("identity002.obj has 100 vertices; the neutral
/// generic_neutral_mesh.obj has 26719"), identity files have a gap, or vertex_indices.json is
/// malformed; IoError if a file exists but cannot be read.
FaceModel read_ict_face_model(const std::filesystem::path& folder, const IctModelOptions& options = {});

/// Reads a glTF mesh with morph targets as a model with no identity modes.
/// \throws as read_gltf; InvalidInput if the mesh has no morph targets.
FaceModel read_gltf_face_model(const std::filesystem::path& path, const GltfReadOptions& options = {});

/// Reads the Surrey Face Model from eos's cereal binary files; `blendshapes` may be empty.
/// \throws IoError if a file cannot be read; InvalidInput naming the file and byte offset where the
/// archive does not have the expected layout (eos MorphableModel version 1, shape-only).
FaceModel read_sfm_face_model(const std::filesystem::path& shape_model,
                              const std::filesystem::path& blendshapes = {});

/// Reads any of the above by what `path` is: a folder with `generic_neutral_mesh.obj` (ICT-FaceKit,
/// read with `ict`), a folder with `sfm_shape_*.bin` (SFM, with its `expression_blendshapes_*.bin`
/// when present), a `.bin` (SFM), a `.glb` / `.gltf`. \throws InvalidInput if it is none of these,
/// or if `ict` names an identity-modes file for a model that is not an ICT-FaceKit folder.
FaceModel read_face_model(const std::filesystem::path& path, const IctModelOptions& ict = {});

/// A captured sequence of blendshape weights (e.g. an iPhone ARKit capture).
struct WeightAnimation {
  std::string source;               ///< the file, and its own description where it has one
  std::vector<std::string> names;   ///< #targets, the capture's blendshape names
  std::vector<float> times;         ///< #frames, seconds
  MatrixXfR weights;                ///< #frames x #targets
  /// Head rotation per frame as stored in the capture (x, y, z, w quaternion in the frame of the
  /// track's node) and the track's name; empty when the capture has no such track.
  std::vector<Eigen::Vector4f> head_rotation;
  std::string head_rotation_track;
};

/// Reads a weight animation: furrow's / facecap's JSON (`target_names`, `times`, `weights`
/// [#frames][#targets], optional `tracks` with `grp_transform.rotation`), or a glTF's first morph
/// weight animation (key values; no head track).
/// \throws IoError if it cannot be read; InvalidInput if it is malformed (rows of the wrong length,
/// non-finite weights, no frames).
WeightAnimation read_weight_animation(const std::filesystem::path& path);

}  // namespace furrow
