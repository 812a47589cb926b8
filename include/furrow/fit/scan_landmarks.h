#pragma once
/// \file
/// The 68 iBUG landmarks of a scan in 3D: read from a file that ships with the scan (menpo LJSON or
/// a plain JSON list), or found by rendering the scan frontally with its texture, detecting the 68
/// points with dlib (furrow/detect/face_landmarks.h) and lifting each onto the surface by a ray cast.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/fit/surface_query.h>

#include <filesystem>
#include <string>
#include <string_view>

namespace furrow {

/// Parses 3D landmarks (#L x 3, in the file's units and frame) from JSON text; `name` labels messages.
/// Accepted: a list of [x, y, z]; an object with "points" or "landmarks" holding such a list (or
/// {"points": [...]}); menpo LJSON v2/v3 (`{"groups": {G: {"landmarks": {"points": [...]}, "labels":
/// [...]}}}`, the first group). A 68-point LJSON whose labels are menpo's older per-part layout
/// (chin 17, leye 6, reye 6, leyebrow 5, nose 9, reyebrow 5, mouth 20, as in the James scan's file)
/// is reordered into iBUG order (jaw, right brow, left brow, nose, right eye, left eye, mouth, where
/// menpo's "l" is the image's left, the subject's right); any other layout is returned as stored.
/// \throws InvalidInput naming the problem (not JSON, no point list, a point that is not three
/// finite numbers).
MatrixX3dR parse_scan_landmarks(std::string_view text, const std::string& name = "landmarks");

/// An orthographic view of a scan along -Z (the camera on +Z looking at the face, +Y up), the frame
/// of ICT-FaceKit, the James scan and Lee Perry-Smith.
struct ScanRenderOptions {
  Index size = 640;          ///< width = height, pixels
  double margin = 0.08;      ///< share of the scan's XY extent added on each side
  double ambient = 0.3;      ///< shade = albedo * (ambient + (1 - ambient) * |n . view|)
};

/// A render and the camera that made it: pixel (x, y) (centres at integers, y down) sees the ray
/// through (origin_x + x * pixel_size, origin_y - y * pixel_size) along -Z.
struct ScanRender {
  Image8 image;              ///< size x size x 3, sRGB
  double origin_x = 0, origin_y = 0, pixel_size = 1, z_start = 0;
  /// The first surface point under a pixel position (found = false on a miss).
  SurfacePoint lift(const SurfaceQuery& scan, double px, double py) const;
};

/// Renders the scan with `texture` (in the scan's UV layout; empty = a grey surface) and head-light
/// shading. \throws InvalidInput on bad options or a texture for a scan without UVs.
ScanRender render_scan(const Mesh& scan, const SurfaceQuery& query, const ImageF& texture, const ScanRenderOptions& options = {});

struct ScanLandmarkOptions {
  ScanRenderOptions render;
  std::filesystem::path shape_predictor;  ///< empty: Debian's libdlib-data model
  int upsample = 1;                       ///< dlib's detector upsampling
  int max_nudge_pixels = 25;  ///< a landmark whose ray misses moves toward the face centre up to this far
};

/// 68 landmarks lifted onto the scan.
struct ScanLandmarks {
  MatrixX3dR points;    ///< 68 x 3, scan frame, iBUG order
  MatrixX2dR pixels;    ///< 68 x 2, where dlib put them in the render
  ScanRender render;
  double detector_score = 0;
};

/// Renders, detects (the largest face) and lifts. \throws InvalidInput if dlib finds no face or a
/// landmark's ray misses the scan even after nudging; IoError if the shape predictor cannot be read.
ScanLandmarks detect_scan_landmarks(const Mesh& scan, const SurfaceQuery& query, const ImageF& texture,
                                    const ScanLandmarkOptions& options = {});

}  // namespace furrow
