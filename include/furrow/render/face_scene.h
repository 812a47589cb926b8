#pragma once
/// \file
/// What the renderer needs to know about a face model: its materials and segmentation classes, and
/// the 2D landmarks to report (docs/render.md#faces).
///
/// Materials are recognised by name, as ICT-FaceKit names them (case-insensitive substrings):
///
/// | material                                   | BSDF                                         | class              |
/// |--------------------------------------------|----------------------------------------------|--------------------|
/// | `face` (M_Face), and any unknown name      | the frame's albedo map, roughness 0.45       | skin               |
/// | `backhead`                                 | the albedo map's mean over the face, 0.5     | skin               |
/// | `gums`, `tongue`                           | (0.42, 0.12, 0.12), 0.35                      | mouth_interior     |
/// | `teeth`                                    | (0.75, 0.70, 0.60), 0.30                      | mouth_interior     |
/// | `sclera`                                   | procedural, 0.08                              | left/right_eye     |
/// | `iris`                                     | procedural, diffuse only (specular 0)         | left/right_eye     |
/// | `lacrimal`, `eyeblend`, `occlusion`        | not rendered (ICT's alpha-blended overlays)  | -                  |
/// | `eyelash`                                  | not rendered (cards for an alpha texture that ICT-FaceKit does not ship; opaque they are black bands) | - |
/// | `cornea` (made by split_corneas())         | a smooth dielectric, ior 1.376 (cornea_ior)  | left/right_eye     |
///
/// The irises and scleras of an eye pair (an iris with the sclera on its side) get a procedural
/// albedo (SurfaceMaterial::eye, texture/eye_texture.h, FaceMaterialOptions::eyes) in the eye's
/// frame: the centre is the iris ball's centroid, the axis through the centroid of its front dome
/// (the vertices at least 80 % as far forward as its front-most one), theta = 0 towards the other
/// eye; each eye's pattern seed is derived from the parameters' seed and its order. The cornea, a
/// smooth dielectric in front of it, refracts it (docs/render.md#eyes). The materials without an
/// ior above use 1.4 (skin's, Weyrich et al. 2006). Left and right come from where the material's
/// vertices are, not its name, and are Face Synthetics': the sides of a frontal image, so the side of
/// +X (the subject's left in ICT-FaceKit) is right_eye. face_segments() refines the skin into the
/// face's parts (geometry/face_regions.h face_parts: nose, lips, brows, ears, neck).

#include <furrow/core/mesh.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/render/path_tracer.h>

#include <memory>
#include <string>
#include <vector>

namespace furrow {

/// Settings of face_materials().
struct FaceMaterialOptions {
  float skin_roughness = 0.45f;
  float skin_specular = 1.0f;
  float ior = 1.4f;
  /// The cornea's index of refraction (1.376, the human cornea's; the aqueous behind it, 1.336, is
  /// taken as the same medium).
  float cornea_ior = 1.376f;
  /// The irises' and scleras' pattern and colour (the identity's eyes).
  EyeTextureParameters eyes;
};

/// One SurfaceMaterial per material of `mesh` (or one when it has none), following the table above.
/// `albedo` is the frame's linear RGB albedo in the mesh's UV layout (may be null: a mid-grey skin).
/// \throws InvalidInput if the albedo map is not linear RGB(A) or the mesh has no UVs while one is given.
std::vector<SurfaceMaterial> face_materials(const Mesh& mesh, std::shared_ptr<const ImageF> albedo,
                                            const FaceMaterialOptions& options = {});

/// ICT-FaceKit's sclera is a closed ball whose front bulges over the iris (the cornea). This moves the
/// sclera faces in front of each iris to a material `<sclera name>_Cornea`, which face_materials()
/// makes a clear dielectric: the iris shows through, refracted. The cornea is the
/// cone about the eye's gaze (sclera centroid to iris centroid) whose half-angle is the widest angle
/// of the iris' front dome (its vertices at least 80 % as far forward as its front-most one); a
/// sclera face is moved when all its vertices are inside. Returns the number of faces moved; meshes
/// without an iris and a sclera on the same side are left unchanged.
Index split_corneas(Mesh& mesh);

/// The classes a face's renders use: 0 to 12 (background, skin, nose, the eyes, brows and ears,
/// mouth interior, top and bottom lip, neck); the metadata's class list.
const std::vector<SegmentClass>& face_segment_classes();

/// True for the classes of skin: skin and the face's parts (nose, brows, ears, lips, neck).
bool is_skin_segment(SegmentClass c);

/// The class of a face part (face_part_names()): nose, top_lip, bottom_lip, mouth_interior and neck as named;
/// brow_right (the subject's right) -> left_brow, brow_left -> right_brow, ear_right -> left_ear,
/// ear_left -> right_ear (Face Synthetics' sides are the image's). \throws InvalidInput for another name.
SegmentClass part_segment_class(const std::string& part);

/// A class per face of `mesh`: its material's (`materials`, one per material as face_materials()
/// gives them), and for faces whose material is skin, the part (face_part_labels(parts)) that at
/// least half of its corners belong to, the most of them (the earlier part on a tie).
/// \throws InvalidInput for a material count or part size that does not match the mesh.
std::vector<SegmentClass> face_segments(const Mesh& mesh, const std::vector<SurfaceMaterial>& materials,
                                        const FaceRegions& parts);

/// The procedural eye albedo of material `material` (whose SurfaceMaterial::eye is `eye`) baked into
/// a `size` x `size` linear RGB image in the material's UV layout (texture/texel_map.h conventions;
/// texels outside its islands black): what `furrow export-blender` gives Cycles.
/// \throws InvalidInput for a mesh without UVs, a material index out of range or a size outside [1, 8192].
ImageF bake_eye_albedo(const Mesh& mesh, Index material, const EyeShading& eye, Index size);

/// Landmark vertices of a face model.
struct FaceLandmarkVertices {
  std::vector<Index> ibug68;  ///< the 68 iBUG / Multi-PIE points, in order (ICT: idx_to_landmark_verts)
  Index pupil_left = -1;      ///< the subject's left (+X) pupil, or -1 when the model has no eyes
  Index pupil_right = -1;
};

/// The pupil vertices: for each iris material (name containing `iris`), the iris vertex farthest
/// along the eye's gaze, the direction from its sclera's centroid to its own centroid. -1 where the
/// mesh has no iris (or no sclera) on that side.
void find_pupil_vertices(const Mesh& mesh, FaceLandmarkVertices& landmarks);

}  // namespace furrow
