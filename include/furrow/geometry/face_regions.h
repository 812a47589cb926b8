#pragma once
/// \file
/// Face regions on a face mesh (docs/regions.md): where expression wrinkles form, defined once from the
/// mesh's 68 iBUG landmark vertices, and used by the procedural furrows (texture/furrows.h), the
/// wrinkle-visibility measurement (render/wrinkle_visibility.h) and anything else that needs "the
/// forehead" or "the crow's feet" of an identity in its own topology.
///
/// The definitions are furrow's own, drawn from the anatomy of dynamic wrinkles (frontalis forehead
/// lines, corrugator glabellar lines, lateral orbicularis crow's feet, nasalis bunny lines, the
/// nasolabial and marionette folds, upper and lower eyelid skin). They are written in the face's
/// frame: x towards the subject's left, y up, z out of the face (ICT-FaceKit's convention; a mesh in
/// another frame must be brought into it first), with lengths in units of the mesh's outer-canthal
/// distance D = |landmark 36 - landmark 45| (about 9 cm on an adult), so they hold for any size and
/// unit. Each region is a soft weight per vertex in [0, 1]: a product of smooth steps (cubic, over a
/// margin of 0.03 D) of the constraints below, zero outside the candidate vertices (the skin).
///
/// | region | constraints (B(x): the brow polyline 17-26; U(x), W(x): the upper and lower lid polylines) |
/// |---|---|
/// | forehead | 0.08 D above B(x) to 0.55 D above it; x from 0.05 D outside landmark 17 to 0.05 D outside 26; facing forward (normal z > 0.35) |
/// | glabella | \|x - x_mid\| under \|x22 - x21\| / 2 + 0.04 D; from 0.05 D below landmark 27 to 0.12 D above B(x_mid) |
/// | crows_feet_{right,left} | 0.03 D to 0.33 D from the outer canthus (36, 45), lateral of it, within 55 degrees of the lateral direction; below B(x) - 0.02 D |
/// | upper_eyelid_{right,left} | between the eye corners; from U(x) up to B(x) - 0.03 D |
/// | lower_eyelid_{right,left} | between the eye corners, 0.03 D beyond each; from W(x) down 0.17 D |
/// | bunny_{right,left} | 0.03 D to 0.16 D from the midline, on its side; from landmark 30 + 0.08 D up to landmark 27 + 0.03 D |
/// | nasolabial_{right,left} | within 0.08 D of the segment from the alar crease (landmark 31/35 moved 0.09 D out and 0.06 D up) to 0.08 D out and 0.03 D below the mouth corner (48/54) |
/// | marionette_{right,left} | within 0.05 D of the segment from 0.02 D out and 0.04 D below the mouth corner to 0.28 D further down (0.01 D out) |
/// | upper_lid_crease_{right,left} | between the eye corners, inside upper_eyelid: within 0.04 D of the line 0.075 D above the lid margin along the skin (shortest edge paths from the margin's edge path through the lid landmarks) |
/// | lower_lid_crease_{right,left} | between the eye corners: within 0.04 D of the line W(x) - 0.06 D |
///
/// | glabellar_line_{right,left} | within 0.03 D of the segment from 0.08 D below the inner brow end (21/22), 40 % of the way from it to the midline, to 0.10 D above it and 0.015 D further out; facing forward (normal z > 0.2) |
///
/// "right" is the subject's right (landmarks 36-41, 17-21, 31, 48: -x). The line regions (nasolabial,
/// marionette, the lid creases, the glabellar lines) also carry each vertex's signed distance to their
/// centre line, in mesh units (the frontal (x, y) plane's, and along the skin for the upper lid
/// crease): a fold is one crease along that line, not a pattern of lines.

#include <furrow/core/mesh.h>
#include <furrow/core/types.h>

#include <string>
#include <vector>

namespace furrow {

struct FaceRegion {
  std::string name;
  std::vector<float> weight;               ///< #V, in [0, 1]
  /// #V: signed distance (mesh units) to the region's centre line, positive on one side of it and
  /// negative on the other (in the frontal (x, y) plane, or along the skin for the upper lid crease);
  /// empty for area regions. Signed so that it interpolates linearly across a triangle the line
  /// crosses: |interpolated offset| is the distance at any point of the surface, where the
  /// interpolated |offset| would keep a crease from reaching its depth between vertices.
  std::vector<float> centerline_offset;
  bool is_line() const { return !centerline_offset.empty(); }
};

struct FaceRegions {
  std::vector<FaceRegion> regions;
  double unit = 0;  ///< D, the outer-canthal distance in mesh units
  /// The region named `name`, or nullptr.
  const FaceRegion* find(const std::string& name) const;
  /// Per vertex, the largest weight of a group's regions (face_region_group_members).
  /// \throws InvalidInput for an unknown group.
  std::vector<float> group_weight(const std::string& group) const;
};

/// The region names, in order.
const std::vector<std::string>& face_region_names();
/// The groups, both sides together: forehead, glabella, crows_feet, eyelids (upper and lower),
/// upper_eyelids, lower_eyelids, bunny_lines, nasolabial, marionette, upper_lid_creases,
/// lower_lid_creases.
const std::vector<std::string>& face_region_groups();
/// The regions of a group. \throws InvalidInput naming the groups for an unknown one.
const std::vector<std::string>& face_region_group_members(const std::string& group);

struct FaceRegionOptions {
  /// Faces whose vertices may belong to a region (the skin: ICT-FaceKit's M_Face); empty = all.
  std::vector<std::string> materials;
};

/// The regions of `neutral` (its rest positions) with the 68 iBUG landmark vertices `ibug68`.
/// \throws InvalidInput for a landmark list that is not 68 vertices of the mesh, coincident outer
/// eye corners, or an unknown material.
FaceRegions face_regions(const Mesh& neutral, const std::vector<Index>& ibug68, const FaceRegionOptions& options = {});

/// The face's parts for segmentation (docs/regions.md#parts): nose, top_lip, bottom_lip,
/// brow_right, brow_left, ear_right, ear_left, mouth_interior, neck ("right" the subject's, as
/// above). Defined as the regions are, from the same landmarks, in units of D, in the face's frame
/// (B(x) the brow polyline 17-26, J(x) the jaw polyline 4-12, M(x) the mouth line through 48, 60,
/// the inner lips' midpoints, 64 and 54):
///
/// | part | on | constraints |
/// |---|---|---|
/// | nose | face | from the nose's base (the polyline 31-35) 0.01 D down, up to 0.06 D above landmark 27; \|x - x_mid\| under a half-width through 0.07 D at the top, 0.13 D at landmark 28, and from landmark 30 down the alae's, \|x35 - x31\| / 2 + 0.06 D |
/// | top_lip, bottom_lip | face | inside the outer lip contour 48-59; above / below M(x) |
/// | brow_{right,left} | face | from 0.02 D beyond the brow's head (21, 22) to 0.02 D beyond its tail (17, 26); from 0.01 D above B(x) down to 0.09 D below it at the head, 0.035 D at the tail (linearly between) |
/// | ear_{right,left} | face | behind the jaw's top landmark (0, 16) by 0.24 D to 0.7 D, from 0.64 D below it to 0.04 D above, outside 0.85 of its distance from the midline |
/// | mouth_interior | other skin | within 0.15 D of the mouth's corners across, from 0.25 D below landmark 57 to 0.3 D above 51, behind the lips' front and in front of 0.5 D behind landmark 0 (a mouth socket) |
/// | neck | face, other skin | below J(x) at the front, rising to the jaw angles' height (landmarks 4, 12) over 0.25 D behind the jaw line |
///
/// Weights are soft over a margin of 0.02 D; face_part_labels() gives each vertex one part.
const std::vector<std::string>& face_part_names();

struct FacePartOptions {
  /// The face's skin, where every part may lie (ICT-FaceKit: M_Face); empty = all faces.
  std::vector<std::string> face_materials;
  /// Other skin the mouth socket and the neck may lie on (ICT-FaceKit: M_BackHead, whose parts are
  /// the scalp with the back of the neck, the mouth socket and the eye sockets); empty = none.
  std::vector<std::string> other_skin_materials;
};

/// The parts of `neutral` (rest positions) with its 68 iBUG landmark vertices.
/// \throws InvalidInput as face_regions().
FaceRegions face_parts(const Mesh& neutral, const std::vector<Index>& ibug68, const FacePartOptions& options = {});

/// The area where expression wrinkles occur (docs/regions.md#expression-area): the face's "hockey
/// mask" and the neck, furrow's own definition, the coarse mask of cleaning (texture/clean.h) and of
/// `furrow fit-expressions`. A weight per vertex in [0, 1] (soft over 0.02 D), the largest of
///
/// - the face: on the face's skin, from the jaw up to 0.6 D above the brow line B(x); across, within
///   0.02 D outside the jaw contour's ends (landmarks 0, 16) from the midline; in depth, in front of
///   0.15 D behind those ends;
/// - the neck part of face_parts();
///
/// times one minus the ears' and the mouth socket's weights (face_parts()).
///
/// So the scalp, the ears, the back of the head and the inside of the mouth are out: there an
/// expression scan's texture (hair, the backdrop, the teeth) is not expression.
/// \throws InvalidInput as face_parts().
std::vector<float> expression_area(const Mesh& neutral, const std::vector<Index>& ibug68, const FacePartOptions& options = {});

/// Where scalp hair grows (docs/regions.md#scalp), furrow's own definition for the hair grooms
/// (render/groom.h): the skin (face and other skin materials) above a hairline whose height depends on
/// the azimuth phi about the head's vertical axis (through x_mid and 0.2 D behind the jaw's top
/// landmarks 0 and 16; phi = 0 the front), linear between the knots
///
/// | phi (deg) | 0 and 30 | 55 | 80 and 105 | 140 | 180 |
/// |---|---|---|---|---|---|
/// | hairline | 0.62 D above the brows (19, 24) | 0.40 D above them (the temples) | 0.05 D above the outer eye corners (the sideburns) | 0.2 D below the jaw's top (0, 16) | 0.35 D below it (the nape) |
///
/// soft over 0.02 D, times one minus the ears' and the mouth socket's weights (face_parts()). Weights
/// per vertex in [0, 1]. \throws InvalidInput as face_parts().
std::vector<float> scalp_area(const Mesh& neutral, const std::vector<Index>& ibug68, const FacePartOptions& options = {});

/// Where a beard grows (docs/regions.md#beard), furrow's own definition for the grooms: the face's
/// skin below the cheek line, a polyline in the frontal plane from the sideburns' foot in front of each
/// ear (the jaw's top landmarks 0 and 16, 0.05 D below the outer eye corners) down to 0.12 D outside
/// the mouth's corners (48, 54) at the nose's base (33), level between them (the moustache's top);
/// above 0.3 D below the jaw line J(x) (4-12; the upper neck) and in front of 0.35 D behind it in
/// depth; within the jaw's top landmarks across; soft over 0.02 D, times one minus the nose's, lips',
/// mouth socket's and ears' weights (face_parts()). \throws InvalidInput as face_parts().
std::vector<float> beard_area(const Mesh& neutral, const std::vector<Index>& ibug68, const FacePartOptions& options = {});

/// Per vertex, the index into `parts.regions` of the part with the largest weight when that weight
/// is at least 0.5 (the earlier part on a tie), else -1.
std::vector<int> face_part_labels(const FaceRegions& parts);

}  // namespace furrow
