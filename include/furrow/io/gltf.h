#pragma once
/// \file
/// glTF 2.0 (.gltf / .glb) reading through tinygltf: one mesh with its morph targets and the
/// weight animations that drive them.
///
/// Conventions: positions in the mesh's local frame (node transforms are not applied: they are
/// rigid or uniform-scale for face assets and do not change tension); the primitives of the mesh are
/// concatenated in order, each a triangle list; texture coordinates are converted to furrow's (OBJ)
/// convention, v = 1 - v_glTF, and kept per vertex (glTF vertices are already split at seams).

#include <furrow/core/mesh.h>

#include <filesystem>
#include <string>
#include <vector>

namespace furrow {

/// A morph target: per-vertex position offsets from the base mesh.
struct MorphTarget {
  std::string name;         ///< from the mesh's extras.targetNames, else "target_<k>"
  MatrixX3fR position_deltas;  ///< #V x 3
};

/// A sampled morph-weight animation of the mesh (an animation channel with path "weights").
struct MorphAnimation {
  std::string name;           ///< the animation's name
  std::string interpolation;  ///< LINEAR, STEP or CUBICSPLINE (the key values are kept, tangents dropped)
  std::vector<float> times;   ///< #keys, seconds
  MatrixXfR weights;          ///< #keys x #targets
};

/// A glTF mesh with morph targets and animations.
struct GltfMesh {
  std::string name;
  Mesh mesh;                           ///< base (rest) mesh
  std::vector<MorphTarget> targets;
  VectorXf default_weights;            ///< #targets (the mesh's `weights`, 0 if absent)
  std::vector<MorphAnimation> animations;
};

/// Which mesh of the file to read.
struct GltfReadOptions {
  /// Mesh name; empty picks the first mesh that has morph targets, else the first mesh.
  std::string mesh_name;
};

/// Reads one mesh of a .gltf or .glb file.
/// \throws IoError if the file cannot be read; InvalidInput if it is not valid glTF, needs an
/// extension furrow cannot decode (meshopt, Draco, quantisation), has no such mesh, or an accessor
/// does not fit its buffer.
GltfMesh read_gltf(const std::filesystem::path& path, const GltfReadOptions& options = {});

/// Index of the morph target called `name`. \throws InvalidInput listing the available names.
Index find_morph_target(const GltfMesh& mesh, const std::string& name);

/// Positions for morph weights: base + sum_k weights[k] * delta_k. \throws InvalidInput if
/// `weights` does not have one entry per target or is not finite.
MatrixX3fR morph_positions(const GltfMesh& mesh, const VectorXf& weights);

/// Positions at key `frame` of animation `animation`.
/// \throws InvalidInput if there is no such animation or key.
MatrixX3fR animation_frame_positions(const GltfMesh& mesh, Index frame, Index animation = 0);

}  // namespace furrow
