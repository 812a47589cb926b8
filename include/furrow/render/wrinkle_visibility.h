#pragma once
/// \file
/// The wrinkle-visibility measurement (docs/eval.md#wrinkle-visibility): for each expression frame, the
/// ablation pair (wrinkles full and none, one seed) and a second seed without wrinkles are rendered
/// with one FaceRenderer, and the visibility (eval/wrinkle_visibility.h) is taken over the skin pixels
/// of each face-region group (geometry/face_regions.h): the pixels whose centre ray hits a base face
/// with mean region weight >= 0.5 and whose segmentation is skin (render/face_scene.h is_skin_segment:
/// the face's parts count as skin), in the render without wrinkles.

#include <furrow/eval/wrinkle_visibility.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/render/face_render.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace furrow {

/// One frame to measure.
struct VisibilityCase {
  std::string name;
  MatrixX3fR positions;  ///< #V x 3, the renderer's topology
};

struct WrinkleVisibilityOptions {
  FaceView view;           ///< its ablation is set per render (full, none); its tension is the frames' with wrinkles
  RenderOptions render;    ///< its seed is the first seed; the second is seed + 1
  VisibilityOptions metric;
  /// The region groups to report (face_region_groups() names); empty = all.
  std::vector<std::string> groups;
  /// Called after each case (for progress), with the case's index.
  std::function<void(std::size_t)> progress;
};

struct GroupVisibility {
  std::string group;
  Visibility visibility;
};

struct CaseVisibility {
  std::string name;
  std::vector<GroupVisibility> groups;
  int subdivision_level = 0;  ///< the frames' level (PreparedFace::subdivision_level)
  /// The three sRGB images, for looking at: with wrinkles, without, without at the second seed.
  Image8 with, without, without_other_seed;
};

/// Measures every case. \throws InvalidInput for an unknown group, positions of the wrong size, or
/// as FaceRenderer::prepare / render.
std::vector<CaseVisibility> measure_wrinkle_visibility(const FaceRenderer& renderer, const FaceRegions& regions,
                                                       const Environment& environment,
                                                       const std::vector<VisibilityCase>& cases,
                                                       const WrinkleVisibilityOptions& options);

/// The pixel mask (H x W) of a region group in a rendered frame: skin pixels whose base face has a mean
/// group weight >= 0.5. `pixel_faces` and `segmentation` as RenderedFace gives them.
std::vector<std::uint8_t> region_pixel_mask(const Mesh& base, const FaceRegions& regions, const std::string& group,
                                            const std::vector<Index>& pixel_faces, const Image8& segmentation);

}  // namespace furrow
