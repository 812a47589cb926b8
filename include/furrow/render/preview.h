#pragma once
/// \file
/// A small z-buffer rasteriser for looking at per-vertex fields on a mesh: orthographic view from a
/// named direction, per-vertex colours interpolated across each polygon, a head-light with a faint
/// specular highlight so that unshaded (black) regions still show their shape. Not the renderer of
/// training images (that is render/path tracing): this one exists so a person can see a tension map.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>

#include <string>

namespace furrow {

/// Where the camera looks from. Axes follow ICT-FaceKit: Y up, +Z out of the face, +X the subject's left.
enum class PreviewView { front, back, left, right, top, bottom, three_quarter };

/// Parses "front", "back", "side" (= left), "left", "right", "top", "bottom", "three-quarter".
/// \throws InvalidInput listing the names.
PreviewView parse_preview_view(const std::string& name);

using ColorsF = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;  ///< #V x 3 linear RGB in [0, 1]

struct PreviewOptions {
  Index width = 800;
  Index height = 800;
  PreviewView view = PreviewView::front;
  int supersample = 2;            ///< samples per pixel along each axis
  float specular = 0.15f;         ///< white highlight strength
  float background = 0.92f;       ///< grey level of the background
  /// Faces to draw, as a half-open range [first, last); empty (both 0) draws every face.
  Index faces_first = 0, faces_last = 0;
  /// Faces the view is fitted to (same convention); empty fits the drawn faces. A face crop:
  /// ICT-FaceKit's narrow face area is 0:6560.
  Index fit_first = 0, fit_last = 0;
};

/// Parses "A:B" (half-open face range) for PreviewOptions. \throws InvalidInput if malformed.
void parse_face_range(const std::string& text, Index& first, Index& last);

/// Renders `positions` (#V x 3) with the faces of `topology`, coloured by `colors` (#V x 3), to an
/// 8-bit sRGB RGB image. \throws InvalidInput on size mismatches or bad options.
Image8 render_preview(const Mesh& topology, PositionsRef positions, const ColorsF& colors,
                      const PreviewOptions& options = {});

/// The tension colour map of the paper's Figure 3: red = compression weight, green = expansion
/// (stretch) weight, black = neither. \throws InvalidInput if the sizes differ.
ColorsF tension_colors(const VectorXf& w_stretch, const VectorXf& w_compress);

}  // namespace furrow
