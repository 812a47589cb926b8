// Procedural furrows on ICT-FaceKit, anatomy as a check (docs/procedural.md): both sides of each
// shape applied together, the dominant furrow direction from the structure tensor of the generated
// height in the regions where those shapes wrinkle a real face, and over every compressed texel the
// angle between the generated furrows and the direction perpendicular to the compression.
#include "support/test_data.h"

#include <furrow/io/obj.h>
#include <furrow/geometry/strain.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/texture/furrows.h>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace furrow {
namespace {
namespace fs = std::filesystem;

constexpr Index kIctSize = 1024;
constexpr double kDeg = 180.0 / std::numbers::pi;

struct IctFurrowScene {
  Mesh neutral = read_obj(test::ict_path("generic_neutral_mesh.obj"));
  std::vector<Index> landmarks = read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts");
  TexelMap texels{neutral, kIctSize, kIctSize, [] {
                    TexelMapOptions o;
                    o.materials = {"M_Face"};
                    o.gutter = 0;
                    return o;
                  }()};
  Eigen::Vector3f landmark(int i) const { return neutral.positions.row(landmarks[static_cast<std::size_t>(i)]).transpose(); }
  // The rest position a texel shows.
  Eigen::Vector3f position(std::size_t i) const {
    const Index t = texels.triangle(i);
    const auto& v = texels.triangle_vertices(t);
    const float b1 = texels.b1(i), b2 = texels.b2(i);
    return ((1 - b1 - b2) * neutral.positions.row(v[0]) + b1 * neutral.positions.row(v[1]) + b2 * neutral.positions.row(v[2]))
        .transpose();
  }
  MatrixX3fR both(const std::string& shape) const {
    MatrixX3fR p = neutral.positions;
    for (const char* side : {"_L", "_R"}) p += read_obj(test::ict_path(shape + side + ".obj")).positions - neutral.positions;
    return p;
  }
};

const IctFurrowScene& scene() {
  static const IctFurrowScene s;
  return s;
}

FurrowOptions ict_options() {
  FurrowOptions o;  // defaults: centimetres, the per-region profiles at severity 0.5
  o.texels.materials = {"M_Face"};
  return o;
}

const FaceRegions& regions() {
  static const FaceRegions r = face_regions(scene().neutral, scene().landmarks, {{"M_Face"}});
  return r;
}

const FurrowGenerator& generator() {
  static const FurrowGenerator g(scene().neutral, ImageF(kIctSize, kIctSize, 3, ColorSpace::srgb, 0.6f),
                                 ImageF(kIctSize, kIctSize, 1, ColorSpace::data, 0.0f), ict_options(), &regions());
  return g;
}

// The dominant furrow direction over the texels `in` selects, as the angle in degrees between the
// furrows on the surface (projected onto the face's frontal x-y plane) and the horizontal (x).
// Structure tensor of the height gradient (texel space) -> furrow direction in texel space -> 3D
// through the rest surface's texel Jacobian (central differences of the texels' positions).
double furrow_angle_to_horizontal(const FurrowMaps& f, const std::function<bool(const Eigen::Vector3f&)>& in,
                                  std::size_t* count) {
  const IctFurrowScene& s = scene();
  Eigen::Matrix2d st = Eigen::Matrix2d::Zero();
  Eigen::Vector3d jx = Eigen::Vector3d::Zero(), jy = Eigen::Vector3d::Zero();
  *count = 0;
  for (Index y = 1; y + 1 < kIctSize; ++y) {
    for (Index x = 1; x + 1 < kIctSize; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * kIctSize + x;
      if (s.texels.triangle(i) < 0 || f.strain.pixels[i] <= 0 || !in(s.position(i))) continue;
      const std::size_t l = i - 1, r = i + 1, u = i - kIctSize, d = i + kIctSize;
      if (s.texels.triangle(l) < 0 || s.texels.triangle(r) < 0 || s.texels.triangle(u) < 0 || s.texels.triangle(d) < 0) continue;
      const double gx = 0.5 * (f.height.pixels[r] - f.height.pixels[l]), gy = 0.5 * (f.height.pixels[d] - f.height.pixels[u]);
      st(0, 0) += gx * gx;
      st(1, 1) += gy * gy;
      st(0, 1) += gx * gy;
      jx += 0.5 * (s.position(r) - s.position(l)).cast<double>();
      jy += 0.5 * (s.position(d) - s.position(u)).cast<double>();
      ++*count;
    }
  }
  st(1, 0) = st(0, 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(st);
  const Eigen::Vector2d g = eig.eigenvectors().col(1);  // dominant gradient (across the furrows)
  const Eigen::Vector2d along(-g.y(), g.x());
  const Eigen::Vector3d v = along.x() * jx + along.y() * jy;
  double a = std::atan2(std::abs(v.y()), std::abs(v.x())) * kDeg;  // 0 = horizontal, 90 = vertical
  return a;
}

TEST(IctFurrows, AnatomyForeheadGlabellaAndNose) {
  const IctFurrowScene& s = scene();
  float brow_y = 0, brow_z = 0;
  for (int i = 17; i <= 26; ++i) {
    brow_y += s.landmark(i).y() / 10;
    brow_z += s.landmark(i).z() / 10;
  }
  const float x_mid = 0.5f * (s.landmark(21).x() + s.landmark(22).x());
  const float half_brows = 0.5f * std::abs(s.landmark(26).x() - s.landmark(17).x());
  const float inner = std::abs(s.landmark(22).x() - s.landmark(21).x());
  const float nose_top = s.landmark(27).y(), nose_mid = s.landmark(29).y();
  const auto forehead = [&](const Eigen::Vector3f& p) {
    return p.y() > brow_y + 1.0f && p.y() < brow_y + 4.5f && std::abs(p.x() - x_mid) < 0.6f * half_brows &&
           p.z() > brow_z - 1.5f;
  };
  // between the brows, above the nasal root: browDown's vertical "11" lines (at the nasal root itself it
  // compresses the skin vertically, and the procerus lines there run across)
  const auto glabella = [&](const Eigen::Vector3f& p) {
    return std::abs(p.x() - x_mid) < 0.35f * inner && p.y() > nose_top + 0.3f && p.y() < brow_y + 0.8f;
  };
  const auto bridge = [&](const Eigen::Vector3f& p) {
    return std::abs(p.x() - x_mid) < 0.9f && p.y() > nose_mid && p.y() < nose_top + 0.2f;
  };
  struct Check {
    const char* shape;
    const char* region;
    std::function<bool(const Eigen::Vector3f&)> in;
    double expected, tolerance;
  };
  const std::vector<Check> checks = {{"browInnerUp", "forehead", forehead, 0.0, 20.0},
                                     {"browOuterUp", "forehead", forehead, 0.0, 20.0},
                                     {"browDown", "between the brows", glabella, 90.0, 25.0},
                                     {"noseSneer", "nose bridge", bridge, 0.0, 25.0}};
  for (std::size_t k = 0; k < checks.size(); ++k) {
    const Check& c = checks[k];
    const FurrowMaps f = generator().generate(s.both(c.shape), k);
    std::size_t n = 0;
    const double angle = furrow_angle_to_horizontal(f, c.in, &n);
    std::printf("[ict furrows] %s_L+R, %s: furrows at %.1f deg from horizontal (expected %.0f +- %.0f), %zu texels\n",
                c.shape, c.region, angle, c.expected, c.tolerance, n);
    EXPECT_GT(n, 200u) << c.shape << ": too few compressed texels in the " << c.region;
    EXPECT_NEAR(angle, c.expected, c.tolerance) << c.shape << ", " << c.region;
  }
}

TEST(IctFurrows, FurrowsRunPerpendicularToTheCompressionEverywhere) {
  // In 16 x 16 texel blocks with furrows: the generated height's dominant gradient (structure tensor)
  // against the direction of strongest compression computed here independently of the generator:
  // each texel's triangle's principal compression from surface_strain (per triangle, not the
  // generator's per-vertex tensors), carried into texel space through the rest surface's texel
  // Jacobian (central differences of the texels' positions), the block's mean weighted by the
  // compressive strain. Blocks weighted by their gradient energy; over every shape applied on both
  // sides.
  const IctFurrowScene& s = scene();
  double weighted = 0, weight = 0;
  std::vector<double> deviations;
  const std::vector<std::string> shapes = {"browInnerUp", "browDown", "eyeSquint", "noseSneer", "mouthSmile", "cheekSquint"};
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const MatrixX3fR deformed = s.both(shapes[k]);
    const FurrowMaps f = generator().generate(deformed, 10 + k);
    const SurfaceStrain strain = surface_strain(s.neutral, deformed);
    constexpr Index B = 16;
    for (Index by = 0; by + B <= kIctSize; by += B) {
      for (Index bx = 0; bx + B <= kIctSize; bx += B) {
        Eigen::Matrix2d st = Eigen::Matrix2d::Zero(), ct = Eigen::Matrix2d::Zero();
        int n = 0;
        for (Index y = std::max<Index>(by, 1); y < std::min<Index>(by + B, kIctSize - 1); ++y) {
          for (Index x = std::max<Index>(bx, 1); x < std::min<Index>(bx + B, kIctSize - 1); ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * kIctSize + x;
            const std::size_t l = i - 1, r = i + 1, u = i - kIctSize, d = i + kIctSize;
            if (f.orientation.pixels[2 * i] == 0 && f.orientation.pixels[2 * i + 1] == 0) continue;
            const Index t = s.texels.triangle(i);
            if (t < 0 || s.texels.triangle(l) < 0 || s.texels.triangle(r) < 0 || s.texels.triangle(u) < 0 ||
                s.texels.triangle(d) < 0)
              continue;
            const double gx = 0.5 * (f.height.pixels[r] - f.height.pixels[l]);
            const double gy = 0.5 * (f.height.pixels[d] - f.height.pixels[u]);
            st(0, 0) += gx * gx;
            st(1, 1) += gy * gy;
            st(0, 1) += gx * gy;
            // How fast the position along the compression grows per texel in x and y: the direction
            // across the furrows in texel space.
            const Eigen::Vector3d dir = strain.compress_direction.row(t).transpose().cast<double>();
            const Eigen::Vector3d jx = 0.5 * (s.position(r) - s.position(l)).cast<double>();
            const Eigen::Vector3d jy = 0.5 * (s.position(d) - s.position(u)).cast<double>();
            Eigen::Vector2d c(dir.dot(jx), dir.dot(jy));
            if (!(c.norm() > 0)) continue;
            c *= std::sqrt(static_cast<double>(strain.compressive_strain(t))) / c.norm();
            ct += c * c.transpose();
            ++n;
          }
        }
        if (n < B * B / 2 || st.trace() <= 0 || ct.trace() <= 0) continue;
        st(1, 0) = st(0, 1);
        const Eigen::Vector2d g = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(st).eigenvectors().col(1);
        const Eigen::Vector2d c = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(ct).eigenvectors().col(1);
        // Furrows perpendicular to the compression: the height's gradient along it.
        const double dev = std::acos(std::min(1.0, std::abs(g.dot(c)))) * kDeg;
        deviations.push_back(dev);
        weighted += st.trace() * dev;
        weight += st.trace();
      }
    }
  }
  ASSERT_GT(deviations.size(), 100u);
  std::sort(deviations.begin(), deviations.end());
  const double mean = weighted / weight;
  const double median = deviations[deviations.size() / 2];
  const double p90 = deviations[deviations.size() * 9 / 10];
  std::printf("[ict furrows] %zu blocks: furrows off perpendicular to the compression by %.1f deg (energy-weighted mean), "
              "median %.1f, 90th percentile %.1f\n",
              deviations.size(), mean, median, p90);
  // 10.3, 6.0 and 22.9 degrees on 2026-12-21; furrows along a fixed direction instead give 38, 38, 78.
  EXPECT_LT(mean, 15.0);
  EXPECT_LT(median, 10.0);
  EXPECT_LT(p90, 30.0);
}

}  // namespace
}  // namespace furrow
