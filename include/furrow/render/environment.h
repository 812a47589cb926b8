#pragma once
/// \file
/// HDR environment lighting: an equirectangular (latitude-longitude) radiance map with importance
/// sampling (docs/render.md#environment).
///
/// Directions are in world space (Y up). The mapping is Blender's after its Y-up to Z-up axis change
/// (Blender x = x, y = -z, z = y), so `furrow export-blender` lights a scene the same way:
///
///     u = 0.5 + atan2(d_z, d_x) / (2 pi)            (wraps around)
///     v = 0.5 + asin(d_y) / pi                      (v = 1 straight up, the image's top row)
///
/// evaluated at d = R_y(rotation_deg) d_world, where R_y is the right-handed rotation about +Y: the same
/// as a Blender Mapping node (type Point) with rotation Z = rotation_deg in front of the Environment
/// Texture. Lookups are bilinear with wrap-around in u (Cycles' "Linear").
/// Sampling is piecewise constant over half-pixel cells (2W x 2H), with probability proportional to
/// the luminance of the bilinear lookup at the cell's centre (which is its mean over the cell) times
/// sin(theta): a marginal distribution over rows and a conditional one within each row. Cells of whole
/// pixels would not follow the lookup: next to a bright lamp pixel a dark pixel reads up to half the
/// lamp's radiance while keeping its own low probability, and its rare samples are fireflies.

#include <furrow/core/image.h>
#include <furrow/core/types.h>

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace furrow {

/// One sample of an Environment.
struct EnvironmentSample {
  Eigen::Vector3d direction;   ///< unit, world space
  Eigen::Vector3f radiance;    ///< linear RGB
  double pdf = 0;              ///< per unit solid angle
};

class Environment {
public:
  /// A constant radiance in every direction (a white furnace for tests).
  static Environment constant(const Eigen::Vector3f& radiance);

  /// `map`: H x W x 3 (or 4, alpha ignored) scene-linear RGB, W >= 2, H >= 2, finite. Negative values
  /// are read as 0 (lossy EXR compression leaves tiny ones: Blender's studio.exr has -3e-6).
  /// `strength` multiplies every value. \throws InvalidInput naming the non-finite pixel, or the size.
  Environment(const ImageF& map, float strength = 1.0f, double rotation_deg = 0.0);

  /// The same map at another strength and rotation: shares this one's pixels and sampling tables (a
  /// dataset builds each environment once and draws strength and rotation per sample), and gives
  /// exactly what Environment(map, strength, rotation_deg) gives. The tables depend on the map only:
  /// the sampling density is the map's luminance, whatever the strength. \throws InvalidInput as the
  /// constructor for a bad strength or rotation.
  Environment with(float strength, double rotation_deg) const;

  /// Radiance arriving from direction `d` (unit, world space).
  Eigen::Vector3f eval(const Eigen::Vector3d& d) const;
  /// Probability density (per solid angle) with which sample() returns direction `d`.
  double pdf(const Eigen::Vector3d& d) const;
  /// eval(d) and pdf(d) together (one mapping of `d`): what a path tracer needs when a ray escapes.
  Eigen::Vector3f eval_with_pdf(const Eigen::Vector3d& d, double& pdf) const;
  /// Draws a direction from two uniform numbers in [0, 1).
  EnvironmentSample sample(double u1, double u2) const;

  /// Direction of map coordinates (u, v) and back, including the rotation.
  Eigen::Vector3d direction(double u, double v) const;
  Eigen::Vector2d map_coordinates(const Eigen::Vector3d& d) const;

  Index width() const { return width_; }
  Index height() const { return height_; }
  float strength() const { return strength_; }
  double rotation_deg() const { return rotation_deg_; }
  bool is_constant() const { return width_ == 0; }

private:
  Environment() = default;
  Environment with_tables(float strength, double rotation_deg) const;  // this one's tables, shared
  Eigen::Vector3f texel(Index y, Index x) const {
    const float* p = &tables_->rgb[(static_cast<std::size_t>(y) * width_ + x) * 3];
    return {p[0], p[1], p[2]};
  }
  // The map's pixels and sampling tables, shared by every strength and rotation of it.
  struct Tables {
    std::vector<float> rgb;              // H x W x 3, linear, negatives read as 0; strength not applied
    Index cells_x = 0, cells_y = 0;      // the sampling grid: 2W x 2H half-pixel cells
    std::vector<double> row_cdf;         // cells_y + 1
    std::vector<float> col_cdf;          // cells_y x (cells_x + 1); float: 8 MB, not 16, for 1024 x 512
    std::vector<float> cell_density;     // cells_y x cells_x: probability x cells / (2 pi^2)
  };
  Eigen::Vector3f lookup(const Eigen::Vector2d& uv) const;  // bilinear at map coordinates
  double density(const Eigen::Vector2d& uv) const;           // pdf per solid angle at map coordinates

  Index width_ = 0, height_ = 0;
  std::shared_ptr<const Tables> tables_;
  float strength_ = 1.0f;               // applied at each lookup
  double rotation_deg_ = 0.0, cos_rot_ = 1.0, sin_rot_ = 0.0;
  Eigen::Vector3f constant_ = Eigen::Vector3f::Zero();
};

}  // namespace furrow
