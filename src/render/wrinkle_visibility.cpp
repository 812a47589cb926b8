#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/render/face_scene.h>
#include <furrow/render/wrinkle_visibility.h>

namespace furrow {
namespace {

Image8 srgb8(const ImageF& color) {
  Image8 out(color.height, color.width, 3, ColorSpace::srgb);
  for (Index y = 0; y < color.height; ++y)
    for (Index x = 0; x < color.width; ++x)
      for (Index c = 0; c < 3; ++c) out.at(y, x, c) = linear_to_srgb8(color.at(y, x, c));
  return out;
}

}  // namespace

std::vector<std::uint8_t> region_pixel_mask(const Mesh& base, const FaceRegions& regions, const std::string& group,
                                            const std::vector<Index>& pixel_faces, const Image8& segmentation) {
  require(pixel_faces.size() == static_cast<std::size_t>(segmentation.width) * segmentation.height,
          "region mask: " + std::to_string(pixel_faces.size()) + " pixel faces for a " + std::to_string(segmentation.width) +
              " x " + std::to_string(segmentation.height) + " segmentation");
  const std::vector<float> w = regions.group_weight(group);
  require(w.size() == static_cast<std::size_t>(base.vertex_count()),
          "region mask: the regions have " + std::to_string(w.size()) + " vertices; the mesh has " +
              std::to_string(base.vertex_count()));
  std::vector<std::uint8_t> face_in(static_cast<std::size_t>(base.face_count()), 0);
  for (Index f = 0; f < base.face_count(); ++f) {
    double s = 0;
    for (Index c = base.face_offsets[f]; c < base.face_offsets[f + 1]; ++c) s += w[static_cast<std::size_t>(base.face_vertices[c])];
    face_in[static_cast<std::size_t>(f)] = s / static_cast<double>(base.face_size(f)) >= 0.5;
  }
  std::vector<std::uint8_t> mask(pixel_faces.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const Index f = pixel_faces[i];
    mask[i] = f >= 0 && f < base.face_count() && face_in[static_cast<std::size_t>(f)] &&
              is_skin_segment(static_cast<SegmentClass>(segmentation.pixels[i * static_cast<std::size_t>(segmentation.channels)]));
  }
  return mask;
}

std::vector<CaseVisibility> measure_wrinkle_visibility(const FaceRenderer& renderer, const FaceRegions& regions,
                                                       const Environment& environment,
                                                       const std::vector<VisibilityCase>& cases,
                                                       const WrinkleVisibilityOptions& options) {
  const std::vector<std::string> groups = options.groups.empty() ? face_region_groups() : options.groups;
  for (const std::string& g : groups) (void)face_region_group_members(g);  // unknown names throw before any render
  std::vector<CaseVisibility> out;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const VisibilityCase& c = cases[k];
    FaceView view = options.view;
    RenderOptions ro = options.render;
    view.ablation = Ablation::full;
    const PreparedFace full = renderer.prepare(c.positions, view);
    view.ablation = Ablation::none;
    const PreparedFace none = renderer.prepare(c.positions, view);
    const RenderedFace with = renderer.render(full, environment, ro);
    const RenderedFace without = renderer.render(none, environment, ro);
    ro.seed = options.render.seed + 1;
    const RenderedFace other = renderer.render(none, environment, ro);
    CaseVisibility cv;
    cv.name = c.name;
    cv.subdivision_level = full.subdivision_level;
    cv.with = srgb8(with.image.color);
    cv.without = srgb8(without.image.color);
    cv.without_other_seed = srgb8(other.image.color);
    for (const std::string& g : groups) {
      const std::vector<std::uint8_t> mask =
          region_pixel_mask(renderer.neutral(), regions, g, without.pixel_faces, without.image.segmentation);
      cv.groups.push_back({g, wrinkle_visibility(cv.with, cv.without, cv.without_other_seed, mask, options.metric)});
    }
    out.push_back(std::move(cv));
    if (options.progress) options.progress(k);
  }
  return out;
}

}  // namespace furrow
