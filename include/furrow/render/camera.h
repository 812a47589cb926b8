#pragma once
/// \file
/// The pinhole camera of the renderer and of every 2D ground truth (docs/render.md#camera).
///
/// Conventions (OpenCV's, the ones landmark datasets and calibration tools use):
/// - camera space: x right, y down, z forward (the viewing direction); a point p_world maps to
///   p_cam = R p_world + t, with [R | t] the world-to-camera matrix;
/// - pixels: u = fx x/z + cx, v = fy y/z + cy; pixel (i, j) covers [i, i+1) x [j, j+1), so its centre
///   is at (i + 0.5, j + 0.5) and the image spans u in [0, width), v in [0, height);
/// - K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], square pixels by default.
/// World space is the face model's: ICT-FaceKit centimetres, Y up, +Z out of the face.

#include <furrow/core/types.h>

#include <Eigen/Geometry>

namespace furrow {

/// A pinhole camera: intrinsics, extrinsics, resolution.
struct Camera {
  Index width = 512;
  Index height = 512;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< intrinsics, pixels
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R of world-to-camera
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   ///< t of world-to-camera

  Eigen::Matrix3d intrinsics() const;      ///< K
  Eigen::Matrix4d world_to_camera() const;  ///< [R t; 0 1]
  Eigen::Vector3d center() const;           ///< the camera's position in world space, -R^T t

  /// Camera-space point of a world point.
  Eigen::Vector3d to_camera(const Eigen::Vector3d& world) const { return rotation * world + translation; }
  /// Pixel coordinates (u, v) and camera-space depth z of a world point (z <= 0: behind the camera).
  Eigen::Vector3d project(const Eigen::Vector3d& world) const;
  /// World-space unit direction of the ray through image point (u, v) (pixel units, continuous).
  Eigen::Vector3d ray_direction(double u, double v) const;
};

/// Checks that a camera is usable: positive size, finite positive focal lengths, finite centre,
/// R orthonormal with det +1, finite t. \throws InvalidInput naming the field.
void validate(const Camera& camera);

/// A camera at `eye` looking at `target`, with `up` (world) pointing up in the image, horizontal
/// field of view `fov_x_deg`, principal point at the image centre and square pixels.
/// \throws InvalidInput if eye == target, up is parallel to the view, or the sizes/fov are out of range.
Camera look_at_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                      Index width, Index height, double fov_x_deg);

}  // namespace furrow
