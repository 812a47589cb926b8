#include <furrow/geometry/displacement.h>
#include <furrow/geometry/primitives.h>
#include <furrow/render/path_tracer.h>

#include "support/expect.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>

namespace furrow {
namespace {

SurfaceMaterial diffuse(float albedo, SegmentClass segment = SegmentClass::skin) {
  SurfaceMaterial m;
  m.name = "diffuse";
  m.albedo = Eigen::Vector3f::Constant(albedo);
  m.specular = 0;
  m.segment = segment;
  return m;
}

SurfaceMaterial clear_glass(float ior) {
  SurfaceMaterial m;
  m.name = "glass";
  m.transmissive = true;
  m.ior = ior;
  return m;
}

// A unit sphere at the origin seen from +Z at distance 4.
struct SphereScene {
  Mesh mesh = make_uv_sphere(192, 96);
  Camera camera = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 64, 64, 40);
};

// Distance along (origin, unit d) to the unit sphere, or -1.
double hit_unit_sphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double b = o.dot(d), c = o.squaredNorm() - 1, disc = b * b - c;
  if (disc < 0) return -1;
  return -b - std::sqrt(disc);
}

TEST(PathTracer, WhiteFurnaceGivesTheAlbedo) {
  SphereScene s;
  const RenderScene scene(s.mesh, {diffuse(0.6f)});
  RenderOptions o;
  o.min_samples = o.max_samples = 64;
  o.noise_target = 0;
  o.max_bounces = 2;
  const RenderResult r = render(scene, s.camera, Environment::constant({1, 1, 1}), o);
  double sum = 0;
  int n = 0;
  for (Index y = 0; y < 64; ++y)
    for (Index x = 0; x < 64; ++x) {
      if (r.segmentation.at(y, x, 0) == 0) continue;
      sum += r.color.at(y, x, 1);
      ++n;
    }
  ASSERT_GT(n, 500);
  EXPECT_FLOAT_EQ(r.color.at(1, 1, 0), 1.0f) << "the background shows the environment";
  EXPECT_NEAR(sum / n, 0.6, 0.006) << "a convex Lambertian object under a uniform sky reflects its albedo";
}

TEST(PathTracer, GlossyLobeNeverCreatesEnergy) {
  // White furnace: a white diffuse + glossy sphere under a uniform white sky reflects at most what
  // falls on it, in every channel, at every roughness and at every angle of view (the glossy lobe's
  // Fresnel weight grows towards the rim, where a missing shadowing term or a diffuse lobe not
  // reduced by (1 - F) shows first). Pixels are averaged in rings of equal view angle.
  SphereScene s;
  const Eigen::Vector3d eye = s.camera.center();
  constexpr int kRings = 4;  // n.v in [0, 0.25), [0.25, 0.5), [0.5, 0.75), [0.75, 1]
  for (const float roughness : {0.05f, 0.3f, 0.6f, 1.0f}) {
    SurfaceMaterial m = diffuse(1.0f);
    m.specular = 1;
    m.roughness = roughness;
    const RenderScene scene(s.mesh, {m});
    RenderOptions o;
    o.min_samples = o.max_samples = 128;
    o.noise_target = 0;
    const RenderResult r = render(scene, s.camera, Environment::constant({1, 1, 1}), o);
    double sum[kRings][3] = {};
    int n[kRings] = {};
    for (Index y = 0; y < 64; ++y)
      for (Index x = 0; x < 64; ++x) {
        if (r.segmentation.at(y, x, 0) == 0) continue;
        const Eigen::Vector3d d = s.camera.ray_direction(x + 0.5, y + 0.5);
        const double t = hit_unit_sphere(eye, d);
        if (t <= 0) continue;
        const double cos_v = -d.dot((eye + t * d).normalized());
        const int ring = std::min(kRings - 1, static_cast<int>(cos_v * kRings));
        for (int c = 0; c < 3; ++c) sum[ring][c] += r.color.at(y, x, c);
        ++n[ring];
      }
    std::printf("[white furnace] roughness %.2f, mean red by n.v ring:", roughness);
    for (int ring = 0; ring < kRings; ++ring) std::printf(" %.4f", n[ring] ? sum[ring][0] / n[ring] : 0.0);
    std::printf("\n");
    for (int ring = 0; ring < kRings; ++ring) {
      ASSERT_GT(n[ring], 60) << "ring " << ring;
      for (int c = 0; c < 3; ++c) {
        const double mean = sum[ring][c] / n[ring];
        EXPECT_LT(mean, 1.01) << "roughness " << roughness << ", n.v ring " << ring << ", channel " << c;
        // GGX loses what it scatters more than once, most at high roughness and grazing views (0.86
        // at roughness 1 in the outermost ring, 2026-12-21).
        EXPECT_GT(mean, ring == 0 ? 0.8 : 0.9) << "roughness " << roughness << ", n.v ring " << ring << ", channel " << c;
      }
    }
  }
}

TEST(PathTracer, NormalsAndDepthMatchTheAnalyticSphere) {
  SphereScene s;
  s.camera = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 96, 96, 40);
  const RenderScene scene(s.mesh, {diffuse(0.5f)});
  RenderOptions o;
  o.min_samples = o.max_samples = 1;
  const RenderResult r = render(scene, s.camera, Environment::constant({1, 1, 1}), o);
  const Eigen::Vector3d eye = s.camera.center();
  double worst_angle = 0, worst_depth = 0;
  int hits = 0, mismatched = 0;
  for (Index y = 0; y < 96; ++y)
    for (Index x = 0; x < 96; ++x) {
      const Eigen::Vector3d d = s.camera.ray_direction(x + 0.5, y + 0.5);
      const double t = hit_unit_sphere(eye, d);
      const bool rendered = r.segmentation.at(y, x, 0) != 0;
      if ((t > 0) != rendered) {
        ++mismatched;  // only where the polygon silhouette and the true one differ
        continue;
      }
      if (!rendered) {
        EXPECT_EQ(r.depth.at(y, x, 0), 0.0f);
        EXPECT_EQ(r.normals.at(y, x, 2), 0.0f);
        continue;
      }
      ++hits;
      const Eigen::Vector3d p = eye + t * d;
      const Eigen::Vector3d n_cam = s.camera.rotation * p.normalized();
      const Eigen::Vector3d got(r.normals.at(y, x, 0), r.normals.at(y, x, 1), r.normals.at(y, x, 2));
      EXPECT_NEAR(got.norm(), 1.0, 1e-5);
      const double angle = std::acos(std::clamp(got.normalized().dot(n_cam), -1.0, 1.0)) * 180 / M_PI;
      const double grazing = std::acos(std::clamp(-d.dot(p.normalized()), -1.0, 1.0)) * 180 / M_PI;
      if (grazing < 80) worst_angle = std::max(worst_angle, angle);
      if (grazing < 80)
        worst_depth = std::max(worst_depth, std::abs(r.depth.at(y, x, 0) - s.camera.to_camera(p).z()));
    }
  EXPECT_GT(hits, 2500);
  EXPECT_LE(mismatched, 8) << "pixels whose centre ray hits one of the sphere and its tessellation only";
  EXPECT_LT(worst_angle, 0.5) << "degrees, away from the silhouette";
  EXPECT_LT(worst_depth, 2e-3)  << "scene units, away from the silhouette (facets of 192 x 96 sag by up to 5e-4)";
  // normals face the camera: camera space z points away from the viewer, so n.z < 0 at the centre
  EXPECT_LT(r.normals.at(48, 48, 2), -0.99f);
}

// A bump map bends the normal as the surface displaced by its heights would: on the plane z = 0 with
// u = (x + 1) / 2 and h = a sin(2 pi k u), the normal is normalize(-dh/dx, 0, 1), dh/dx = a pi k
// cos(2 pi k u); a flat bump map renders the same bytes as none; the y direction (v) is bent too.
TEST(PathTracer, ABumpMapBendsTheNormalAsTheDisplacedSurfaceWould) {
  const Mesh plane = make_grid(8, 8, 2.0f, 2.0f);
  const Camera cam = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 64, 64, 25);
  const double a = 0.02, k = 3;
  for (const bool along_v : {false, true}) {
    auto map = std::make_shared<ImageF>(along_v ? 256 : 4, along_v ? 4 : 256, 1, ColorSpace::data);
    for (Index y = 0; y < map->height; ++y)
      for (Index x = 0; x < map->width; ++x) {
        // texel centres: u = (x + 0.5) / W, v = 1 - (y + 0.5) / H
        const double t = along_v ? 1.0 - (y + 0.5) / map->height : (x + 0.5) / map->width;
        map->at(y, x, 0) = static_cast<float>(std::sin(2 * M_PI * k * t));
      }
    SurfaceMaterial m = diffuse(0.5f);
    m.bump_map = map;
    m.bump_scale = static_cast<float>(a);
    RenderOptions o;
    o.min_samples = o.max_samples = 1;
    const RenderResult r = render(RenderScene(plane, {m}), cam, Environment::constant({1, 1, 1}), o);
    double worst = 0, largest_tilt = 0;
    int hits = 0;
    for (Index y = 0; y < 64; ++y)
      for (Index x = 0; x < 64; ++x) {
        if (r.segmentation.at(y, x, 0) == 0) continue;
        const Eigen::Vector3d d = cam.ray_direction(x + 0.5, y + 0.5);
        const Eigen::Vector3d p = cam.center() + (-cam.center().z() / d.z()) * d;  // on z = 0
        const double c = along_v ? p.y() : p.x();
        if (std::abs(c) > 0.9) continue;  // the map's clamped border
        const double slope = a * M_PI * k * std::cos(2 * M_PI * k * (c + 1) / 2);
        const Eigen::Vector3d n = (along_v ? Eigen::Vector3d(0, -slope, 1) : Eigen::Vector3d(-slope, 0, 1)).normalized();
        const Eigen::Vector3d expected = cam.rotation * n;
        const Eigen::Vector3d got(r.normals.at(y, x, 0), r.normals.at(y, x, 1), r.normals.at(y, x, 2));
        worst = std::max(worst, std::acos(std::clamp(got.dot(expected), -1.0, 1.0)) * 180 / M_PI);
        largest_tilt = std::max(largest_tilt, std::atan(std::abs(slope)) * 180 / M_PI);
        ++hits;
      }
    std::printf("[path tracer] bump along %s: normals within %.3f deg of the displaced surface's (tilts up to %.1f deg), %d pixels\n",
                along_v ? "v" : "u", worst, largest_tilt, hits);
    EXPECT_GT(hits, 1000);
    EXPECT_GT(largest_tilt, 10.0);
    EXPECT_LT(worst, 0.3);
  }
  // a flat bump map changes nothing
  SurfaceMaterial flat = diffuse(0.5f);
  flat.bump_map = std::make_shared<ImageF>(16, 16, 1, ColorSpace::data, 0.25f);
  RenderOptions o;
  o.min_samples = o.max_samples = 4;
  const RenderResult with = render(RenderScene(plane, {flat}), cam, Environment::constant({1, 1, 1}), o);
  const RenderResult without = render(RenderScene(plane, {diffuse(0.5f)}), cam, Environment::constant({1, 1, 1}), o);
  EXPECT_EQ(with.color.pixels, without.color.pixels);
  EXPECT_EQ(with.normals.pixels, without.normals.pixels);
  // a bad bump map is refused, naming the material
  SurfaceMaterial bad = diffuse(0.5f);
  bad.bump_map = std::make_shared<ImageF>(4, 4, 3, ColorSpace::data, 0.0f);
  test::expect_invalid([&] { RenderScene(plane, {bad}); }, "render material 'diffuse''s bump map");
}

// Displacement and bump from one map: a coarse grid displaced by h = a sin(2 pi k u) at its vertices
// carries the wave only piecewise-linearly, and its own interpolated normals follow it loosely; shaded
// with the undisplaced surface's normals bent by the whole map as a bump, the normals follow the true
// surface z = h(x) closely while the geometry stays displaced (FaceRendererOptions::bump).
TEST(PathTracer, TheUndisplacedNormalsBumpedByTheMapFollowTheTrueSurface) {
  Mesh grid = make_grid(12, 2, 2.0f, 2.0f);
  const Camera cam = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 64, 64, 25);
  const double a = 0.03, k = 3;
  auto map = std::make_shared<ImageF>(4, 512, 1, ColorSpace::data);
  for (Index y = 0; y < map->height; ++y)
    for (Index x = 0; x < map->width; ++x) map->at(y, x, 0) = static_cast<float>(std::sin(2 * M_PI * k * (x + 0.5) / map->width));
  const MatrixX3fR flat = angle_weighted_normals(grid, grid.positions);
  for (Index v = 0; v < grid.vertex_count(); ++v)
    grid.positions(v, 2) = static_cast<float>(a) * sample_height(*map, grid.uvs(v, 0), grid.uvs(v, 1));
  const MatrixX3fR displaced = angle_weighted_normals(grid, grid.positions);
  SurfaceMaterial plain = diffuse(0.5f), bumped = diffuse(0.5f);
  bumped.bump_map = map;
  bumped.bump_scale = static_cast<float>(a);
  RenderOptions o;
  o.min_samples = o.max_samples = 1;
  const auto mean_error = [&](const RenderScene& scene) {
    const RenderResult r = render(scene, cam, Environment::constant({1, 1, 1}), o);
    double sum = 0;
    int n = 0;
    for (Index y = 0; y < 64; ++y)
      for (Index x = 0; x < 64; ++x) {
        const Index t = r.triangles[static_cast<std::size_t>(y * 64 + x)];
        if (t < 0) continue;
        // the hit's u from the scene triangle's corners is not exposed; the ray's crossing of z = 0 is
        // within 0.03 x the ray's slope (under 0.01) of it
        const Eigen::Vector3d d = cam.ray_direction(x + 0.5, y + 0.5);
        const Eigen::Vector3d p = cam.center() + (-cam.center().z() / d.z()) * d;
        const double u = (p.x() + 1) / 2;
        if (u < 0.05 || u > 0.95) continue;
        const double slope = a * 2 * M_PI * k * std::cos(2 * M_PI * k * u) / 2;  // dh/dx, x = 2u - 1
        const Eigen::Vector3d expected = cam.rotation * Eigen::Vector3d(-slope, 0, 1).normalized();
        const Eigen::Vector3d got(r.normals.at(y, x, 0), r.normals.at(y, x, 1), r.normals.at(y, x, 2));
        sum += std::acos(std::clamp(got.dot(expected), -1.0, 1.0)) * 180 / M_PI;
        ++n;
      }
    return sum / std::max(n, 1);
  };
  const double mesh_only = mean_error(RenderScene(grid, {plain}, displaced));
  const double with_bump = mean_error(RenderScene(grid, {bumped}, flat));
  std::printf("[path tracer] coarse displaced grid: normals off the true surface by %.2f deg on average from the mesh's "
              "own normals, %.2f with the undisplaced normals bumped by the map\n",
              mesh_only, with_bump);
  EXPECT_GT(mesh_only, 1.0);
  EXPECT_LT(with_bump, 0.35 * mesh_only);
}

TEST(PathTracer, SegmentationCoversExactlyTheRenderedPixels) {
  SphereScene s;
  // left half (+X, the subject's left) is "left_eye", the rest skin
  std::vector<SegmentClass> classes(s.mesh.face_count(), SegmentClass::skin);
  for (Index f = 0; f < s.mesh.face_count(); ++f) {
    double cx = 0;
    for (Index c = s.mesh.face_offsets[f]; c < s.mesh.face_offsets[f + 1]; ++c)
      cx += s.mesh.positions(s.mesh.face_vertices[c], 0);
    if (cx > 0) classes[f] = SegmentClass::left_eye;
  }
  const RenderScene scene(s.mesh, {diffuse(0.5f)}, {}, classes);
  RenderOptions o;
  o.min_samples = o.max_samples = 16;
  o.noise_target = 0;
  o.transparent_background = true;
  const RenderResult r = render(scene, s.camera, Environment::constant({1, 1, 1}), o);
  for (Index y = 0; y < 64; ++y)
    for (Index x = 0; x < 64; ++x) {
      const auto seg = static_cast<SegmentClass>(r.segmentation.at(y, x, 0));
      const float a = r.color.at(y, x, 3);
      if (seg == SegmentClass::background) {
        EXPECT_LT(a, 1.0f) << x << "," << y << ": a background centre ray, yet every sample hit";
      } else {
        EXPECT_GT(a, 0.0f) << x << "," << y;
        EXPECT_EQ(seg, x >= 32 ? SegmentClass::left_eye : SegmentClass::skin) << x << "," << y;
      }
      if (a == 0.0f) {
        EXPECT_EQ(r.color.at(y, x, 0), 0.0f) << "transparent background has no radiance";
      }
    }
  EXPECT_EQ(r.segmentation.at(32, 48, 0), static_cast<int>(SegmentClass::left_eye));
  EXPECT_EQ(r.segmentation.at(32, 2, 0), 0);
}

TEST(PathTracer, ProjectedVertexLandsOnItsRenderedMarker) {
  // A fine plane seen obliquely; the four quads around one vertex are the marker.
  Mesh plane = make_grid(40, 40, 10, 10);
  const Camera cam = look_at_camera({3, -2, 9}, {0.4, 0.3, 0}, {0, 1, 0}, 256, 192, 50);
  for (Index target : {Index(21 * 41 + 19), Index(12 * 41 + 30), Index(26 * 41 + 8)}) {
    std::vector<SegmentClass> classes(plane.face_count(), SegmentClass::skin);
    for (Index f = 0; f < plane.face_count(); ++f)
      for (Index c = plane.face_offsets[f]; c < plane.face_offsets[f + 1]; ++c)
        if (plane.face_vertices[c] == target) classes[f] = SegmentClass::nose;
    const RenderScene scene(plane, {diffuse(0.5f)}, {}, classes);
    RenderOptions o;
    o.min_samples = o.max_samples = 1;
    const RenderResult r = render(scene, cam, Environment::constant({1, 1, 1}), o);
    double sx = 0, sy = 0, n = 0;
    for (Index y = 0; y < r.segmentation.height; ++y)
      for (Index x = 0; x < r.segmentation.width; ++x)
        if (r.segmentation.at(y, x, 0) == static_cast<int>(SegmentClass::nose)) {
          sx += x + 0.5;
          sy += y + 0.5;
          ++n;
        }
    ASSERT_GT(n, 20) << "the marker is visible";
    MatrixX3dR p(1, 3);
    p.row(0) = plane.positions.row(target).cast<double>();
    const ProjectedPoints pp = project_points(scene, cam, p);
    EXPECT_EQ(pp.visible[0], 1);
    EXPECT_NEAR(pp.pixels(0, 0), sx / n, 0.3) << "pixels";
    EXPECT_NEAR(pp.pixels(0, 1), sy / n, 0.3) << "pixels";
  }
}

TEST(PathTracer, VisibilityFromRayCasting) {
  SphereScene s;
  const RenderScene scene(s.mesh, {diffuse(0.5f)});
  MatrixX3dR pts(4, 3);
  pts << 0, 0, 1,        // nearest point, facing the camera
      0, 0, -1,          // the far side
      0.6, 0.0, 0.8,     // front, off centre
      0, 0, 3;           // in front of the sphere, in the air
  const ProjectedPoints pp = project_points(scene, s.camera, pts);
  EXPECT_EQ(pp.visible[0], 1);
  EXPECT_EQ(pp.visible[1], 0);
  EXPECT_EQ(pp.visible[2], 1);
  EXPECT_EQ(pp.visible[3], 1);
  EXPECT_NEAR(pp.pixels(0, 0), 32, 1e-9);
  EXPECT_NEAR(pp.depth[1], 5, 1e-9);
  MatrixX3dR outside(1, 3);
  outside << 100, 0, 0;
  EXPECT_EQ(project_points(scene, s.camera, outside).visible[0], 0) << "outside the image";
}

TEST(PathTracer, SameSeedSameBytesOnAnyThreadCount) {
  SphereScene s;
  ImageF env_map(8, 16, 3, ColorSpace::linear, 0.2f);
  env_map.at(1, 4, 0) = 30;
  const Environment env(env_map);
  SurfaceMaterial m = diffuse(0.7f);
  m.specular = 1;
  const RenderScene scene(s.mesh, {m});
  RenderOptions o;
  o.min_samples = 8;
  o.max_samples = 64;
  o.noise_target = 0.05;
  o.seed = 11;
  const RenderResult a = render(scene, s.camera, env, o);
  RenderResult b;
  tbb::task_arena one(1);
  one.execute([&] { b = render(scene, s.camera, env, o); });
  EXPECT_EQ(a.color.pixels, b.color.pixels);
  EXPECT_EQ(a.samples.pixels, b.samples.pixels);
  EXPECT_LT(a.mean_samples, 64) << "adaptive sampling stops early somewhere";
  EXPECT_GT(a.mean_samples, 8);
  o.seed = 12;
  const RenderResult c = render(scene, s.camera, env, o);
  EXPECT_NE(a.color.pixels, c.color.pixels);
}

// A sample whose radiance is not finite is left out of its pixel (as 0) and counted, not hidden:
// an environment whose radiance overflows float (finite pixels of 1e38 at strength 100) makes every
// sample infinite.
TEST(PathTracer, NonFiniteSamplesAreCountedNotHidden) {
  SphereScene s;
  s.camera = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 16, 16, 40);
  RenderOptions o;
  o.min_samples = o.max_samples = 4;
  o.noise_target = 0;
  const RenderScene scene(s.mesh, {diffuse(0.6f)});
  EXPECT_EQ(render(scene, s.camera, Environment::constant({1, 1, 1}), o).nonfinite_samples, 0);
  const Environment overflowing(ImageF(8, 16, 3, ColorSpace::linear, 1e38f), 100.0f);
  const RenderResult r = render(scene, s.camera, overflowing, o);
  EXPECT_EQ(r.nonfinite_samples, 4 * 16 * 16) << "every sample sees the infinite sky";
  for (float v : r.color.pixels) ASSERT_TRUE(std::isfinite(v)) << "the image stays finite";
}

// A smooth dielectric (SurfaceMaterial::transmissive). Under a uniform white sky a clear glass ball
// neither absorbs nor emits: every pixel on it is the sky's 1.
TEST(PathTracer, AGlassBallInTheWhiteFurnaceIsInvisible) {
  SphereScene s;
  const SurfaceMaterial glass = clear_glass(1.5f);
  const RenderScene scene(s.mesh, {glass});
  RenderOptions o;
  o.min_samples = o.max_samples = 32;
  o.noise_target = 0;
  o.max_bounces = 16;
  const RenderResult r = render(scene, s.camera, Environment::constant({1, 1, 1}), o);
  double sum = 0, worst = 0;
  int n = 0;
  for (Index y = 0; y < 64; ++y)
    for (Index x = 0; x < 64; ++x) {
      if (r.segmentation.at(y, x, 0) == 0) continue;
      sum += r.color.at(y, x, 1);
      worst = std::max(worst, std::abs(r.color.at(y, x, 1) - 1.0));
      ++n;
    }
  ASSERT_GT(n, 500);
  std::printf("[path tracer] glass ball in the furnace: mean %.4f, worst pixel off by %.4f\n", sum / n, worst);
  EXPECT_NEAR(sum / n, 1.0, 0.01);
  EXPECT_LT(worst, 0.1);
}

// A ball lens inverts what lies behind it: under a sky bright above (y > 0) and dark below, the
// refracted rays through the ball's upper half come out heading down and see the dark half (the
// winding tells the ray's side: make_uv_sphere's faces are counter-clockwise from outside). Its
// shadow rays pass through: a floor under a glass ball is lit as if the ball were not there.
TEST(PathTracer, GlassRefractsTheCameraRaysAndLetsShadowRaysThrough) {
  SphereScene s;
  const SurfaceMaterial glass = clear_glass(1.5f);
  ImageF sky(32, 64, 3, ColorSpace::linear, 0.0f);
  for (Index y = 0; y < 16; ++y)
    for (Index x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) sky.at(y, x, c) = 1.0f;
  const Environment env(sky);
  RenderOptions o;
  o.min_samples = o.max_samples = 16;
  o.noise_target = 0;
  o.max_bounces = 8;
  const RenderResult r = render(RenderScene(s.mesh, {glass}), s.camera, env, o);
  double upper = 0, lower = 0;
  int nu = 0, nl = 0;
  for (Index y = 0; y < 64; ++y)
    for (Index x = 20; x < 44; ++x) {
      if (r.segmentation.at(y, x, 0) == 0) continue;
      const double dy = 31.5 - y;  // > 0 above the centre
      if (dy > 4 && dy < 10) upper += r.color.at(y, x, 1), ++nu;
      if (dy < -4 && dy > -10) lower += r.color.at(y, x, 1), ++nl;
    }
  ASSERT_GT(nu, 50);
  ASSERT_GT(nl, 50);
  std::printf("[path tracer] ball lens: upper half %.3f, lower half %.3f\n", upper / nu, lower / nl);
  EXPECT_LT(upper / nu, 0.3) << "the upper half shows the dark sky below";
  EXPECT_GT(lower / nl, 0.7) << "the lower half shows the bright sky above";

  // a diffuse floor below the ball, lit from straight above: its shadow rays pass through the glass
  Mesh floor = make_grid(4, 4, 8.0f, 8.0f);  // in the xy plane: turn it into y = -1.2
  for (Index v = 0; v < floor.vertex_count(); ++v) {
    const float x = floor.positions(v, 0), y = floor.positions(v, 1);
    floor.positions.row(v) = Eigen::Vector3f(x, -1.2f, -y);
  }
  Mesh both = s.mesh;
  const Index base = both.vertex_count();
  both.positions.conservativeResize(base + floor.vertex_count(), 3);
  both.positions.bottomRows(floor.vertex_count()) = floor.positions;
  both.material_names = {"glass", "floor"};
  both.face_materials.assign(static_cast<std::size_t>(s.mesh.face_count()), 0);
  for (Index f = 0; f < floor.face_count(); ++f) {
    for (Index c = floor.face_offsets[f]; c < floor.face_offsets[f + 1]; ++c) both.face_vertices.push_back(base + floor.face_vertices[c]);
    both.face_offsets.push_back(static_cast<Index>(both.face_vertices.size()));
    both.face_materials.push_back(1);
  }
  both.uvs.resize(0, 2);
  both.face_uvs.clear();
  const RenderScene with_ball(both, {glass, diffuse(0.5f)});
  EXPECT_FALSE(with_ball.occluded({0, -1.1, 0}, {0, 1, 0}, 0.0, 100.0)) << "a shadow ray through the ball";
  EXPECT_TRUE(with_ball.intersect({0, -1.1, 0}, {0, 1, 0}, 0.0, 100.0).hit) << "a camera ray meets it";
}

TEST(PathTracer, RejectsBadScenesAndOptions) {
  SphereScene s;
  test::expect_invalid([&] { RenderScene sc(s.mesh, {}); }, "1 material(s), 0 given");
  SurfaceMaterial m = diffuse(0.5f);
  m.roughness = 2;
  test::expect_invalid([&] { RenderScene sc(s.mesh, {m}); }, "roughness");
  m = diffuse(0.5f);
  m.visible = false;
  test::expect_invalid([&] { RenderScene sc(s.mesh, {m}); }, "no visible faces");
  test::expect_invalid([&] { RenderScene sc(s.mesh, {diffuse(0.5f)}, MatrixX3fR::Zero(3, 3)); }, "3 vertex normals");
  const RenderScene scene(s.mesh, {diffuse(0.5f)});
  RenderOptions o;
  o.max_samples = 0;
  test::expect_invalid([&] { render(scene, s.camera, Environment::constant({1, 1, 1}), o); }, "max_samples");
}


// Strands (core/strands.h) shaded by the hair BSDF: a single white fibre (eumelanin 0) in a white
// furnace scatters all the light it receives (its BSDF integrates to 1 and the ray that leaves it
// does not meet it again), so it is as bright as the sky; a black one (eumelanin 8) is dark. The
// strands leave the surfaces' ground truth (classes, normals, depth) as it was, and a bad strand is
// refused naming it.
TEST(PathTracer, AWhiteFibreInTheWhiteFurnaceIsAsBrightAsTheSky) {
  // a tiny black plane far away, so that the scene has a surface that hides no sky from the fibre, a
  // horizontal tube across the view
  Mesh plane = make_grid(2, 2, 0.01f, 0.01f);
  for (Index v = 0; v < plane.vertex_count(); ++v) plane.positions(v, 2) = -500.0f;
  const Camera cam = look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 64, 64, 30);
  auto fibre = [](double eumelanin) {
    StrandGroup g;
    g.material.name = "fibre";
    g.material.eumelanin = eumelanin;
    g.strands.points.resize(3, 3);
    g.strands.points << -3, 0, 0, 0, 0.05f, 0, 3, 0, 0;
    g.strands.radii = VectorXf::Constant(3, 0.25f);
    g.strands.offsets = {0, 3};
    return g;
  };
  RenderOptions o;
  o.min_samples = o.max_samples = 256;
  o.noise_target = 0;
  const Environment white = Environment::constant({1, 1, 1});
  const RenderResult bare = render(RenderScene(plane, {diffuse(0.0f)}), cam, white, o);
  for (const double eumelanin : {0.0, 8.0}) {
    const RenderScene scene(plane, {diffuse(0.0f)}, {}, {}, {fibre(eumelanin)});
    EXPECT_EQ(scene.strand_count(), 1);
    EXPECT_EQ(scene.strand_segment_count(), 2);
    const RenderResult r = render(scene, cam, white, o);
    EXPECT_EQ(r.nonfinite_samples, 0);
    // the fibre's rows: the middle of the image, away from its ends
    double sum = 0;
    int n = 0;
    for (Index y = 30; y < 34; ++y)
      for (Index x = 16; x < 48; ++x) {
        sum += (r.color.at(y, x, 0) + r.color.at(y, x, 1) + r.color.at(y, x, 2)) / 3.0;
        ++n;
      }
    const double mean = sum / n;
    std::printf("[path tracer] a fibre of eumelanin %.0f in the white furnace: mean radiance %.4f over %d pixels\n",
                eumelanin, mean, n);
    if (eumelanin == 0.0) {
      EXPECT_NEAR(mean, 1.0, 0.03);
    } else {
      EXPECT_LT(mean, 0.3);
      EXPECT_GT(mean, 0.01) << "the cuticle still reflects";
    }
    EXPECT_EQ(r.segmentation.pixels, bare.segmentation.pixels) << "strands are not in the ground truth";
    EXPECT_EQ(r.depth.pixels, bare.depth.pixels);
    EXPECT_EQ(r.normals.pixels, bare.normals.pixels);
  }
  StrandGroup bad = fibre(1.0);
  bad.strands.radii[1] = -1;
  test::expect_invalid([&] { RenderScene(plane, {diffuse(0.0f)}, {}, {}, {bad}); },
                       "render strands 'fibre': strand 0 point 1 has radius");
  StrandGroup bad_melanin = fibre(-1.0);
  test::expect_invalid([&] { RenderScene(plane, {diffuse(0.0f)}, {}, {}, {bad_melanin}); }, "render strands 'fibre'");
}

}  // namespace
}  // namespace furrow
