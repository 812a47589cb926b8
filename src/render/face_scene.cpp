#include <furrow/render/face_scene.h>

#include <furrow/core/error.h>
#include <furrow/core/hash.h>
#include <furrow/texture/texel_map.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <string>

namespace furrow {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

// Mean x of the vertices used by faces of material `m` (0 when none).
double material_mean_x(const Mesh& mesh, Index m) {
  double sum = 0;
  std::size_t n = 0;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (mesh.face_materials.empty() || mesh.face_materials[f] != m) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      sum += mesh.positions(mesh.face_vertices[c], 0);
      ++n;
    }
  }
  return n ? sum / n : 0.0;
}

Eigen::Vector3f mean_albedo_over(const Mesh& mesh, const ImageF& albedo, const std::vector<Index>& mats) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double n = 0;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index m = mesh.face_materials.empty() ? 0 : mesh.face_materials[f];
    if (!mats.empty() && std::find(mats.begin(), mats.end(), m) == mats.end()) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const double u = mesh.uvs(mesh.face_uvs[c], 0), v = mesh.uvs(mesh.face_uvs[c], 1);
      const double fu = u - std::floor(u), fv = v - std::floor(v);
      const Index x = std::clamp<Index>(static_cast<Index>(fu * albedo.width), 0, albedo.width - 1);
      const Index y = std::clamp<Index>(static_cast<Index>((1 - fv) * albedo.height), 0, albedo.height - 1);
      for (int k = 0; k < 3; ++k) sum[k] += albedo.at(y, x, k);
      n += 1;
    }
  }
  if (n == 0) return Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  return (sum / n).cast<float>().cwiseMax(0.0f).cwiseMin(1.0f);
}

}  // namespace

namespace {
void attach_eye_shading(const Mesh& mesh, const EyeTextureParameters& texture, std::vector<SurfaceMaterial>& materials);
}  // namespace

std::vector<SurfaceMaterial> face_materials(const Mesh& mesh, std::shared_ptr<const ImageF> albedo,
                                            const FaceMaterialOptions& o) {
  if (albedo) {
    require(!albedo->empty() && (albedo->channels == 3 || albedo->channels == 4) &&
                albedo->color_space == ColorSpace::linear,
            "face materials: the albedo map must be a linear RGB or RGBA image");
    require(mesh.has_uvs(), "face materials: an albedo map needs a mesh with UVs");
  }
  const std::vector<std::string> names = mesh.material_names.empty() ? std::vector<std::string>{"face"}
                                                                      : mesh.material_names;
  std::vector<SurfaceMaterial> out(names.size());
  std::vector<Index> skin_materials;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string n = lower(names[i]);
    const bool special = has(n, "backhead") || has(n, "gums") || has(n, "tongue") || has(n, "teeth") ||
                         has(n, "sclera") || has(n, "iris") || has(n, "eyelash") || has(n, "lacrimal") ||
                         has(n, "eyeblend") || has(n, "occlusion") || has(n, "cornea");
    if (!special) skin_materials.push_back(static_cast<Index>(i));
  }
  const Eigen::Vector3f skin_mean = albedo ? mean_albedo_over(mesh, *albedo, skin_materials)
                                           : Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  for (std::size_t i = 0; i < names.size(); ++i) {
    SurfaceMaterial& m = out[i];
    m.name = names[i];
    m.ior = o.ior;
    const std::string n = lower(names[i]);
    // Face Synthetics names sides as a frontal image shows them: its right eye is the subject's left (+X)
    const SegmentClass eye_side = material_mean_x(mesh, static_cast<Index>(i)) > 0 ? SegmentClass::right_eye
                                                                                   : SegmentClass::left_eye;
    if (has(n, "cornea")) {
      m.transmissive = true;
      m.ior = o.cornea_ior;
      m.roughness = 0.0f;
      m.segment = eye_side;
      m.occludes_points = false;  // the iris and its pupil landmark are seen through it
    } else if (has(n, "lacrimal") || has(n, "eyeblend") || has(n, "occlusion")) {
      m.visible = false;
    } else if (has(n, "backhead")) {
      m.albedo = skin_mean;
      m.roughness = 0.5f;
      m.specular = o.skin_specular;
    } else if (has(n, "gums") || has(n, "tongue")) {
      m.albedo = {0.42f, 0.12f, 0.12f};
      m.roughness = 0.35f;
      m.segment = SegmentClass::mouth_interior;
    } else if (has(n, "teeth")) {
      m.albedo = {0.75f, 0.70f, 0.60f};
      m.roughness = 0.30f;
      m.segment = SegmentClass::mouth_interior;
    } else if (has(n, "sclera") && !has(n, "cornea")) {
      m.albedo = {0.78f, 0.74f, 0.70f};
      m.roughness = 0.08f;
      m.segment = eye_side;
    } else if (has(n, "iris")) {
      m.albedo = {0.10f, 0.06f, 0.035f};
      m.roughness = 0.08f;
      m.specular = 0.0f;  // the stroma is matte: the cornea in front of it is what shines
      m.segment = eye_side;
    } else if (has(n, "eyelash")) {  // alpha-textured cards, and ICT-FaceKit ships no texture for them
      m.visible = false;
      m.segment = eye_side;
      m.occludes_points = false;
    } else {  // the face and anything unknown: skin with the albedo map
      m.albedo = skin_mean;
      m.albedo_map = albedo;
      m.roughness = o.skin_roughness;
      m.specular = o.skin_specular;
    }
  }
  attach_eye_shading(mesh, o.eyes, out);
  return out;
}

namespace {
struct Part {
  Index material = -1;
  std::vector<Index> vertices;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

Part collect_part(const Mesh& mesh, Index m) {
  Part p;
  p.material = m;
  std::vector<char> seen(mesh.vertex_count(), 0);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (mesh.face_materials[f] != m) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const Index v = mesh.face_vertices[c];
      if (!seen[v]) {
        seen[v] = 1;
        p.vertices.push_back(v);
        p.centroid += mesh.positions.row(v).cast<double>().transpose();
      }
    }
  }
  if (!p.vertices.empty()) p.centroid /= static_cast<double>(p.vertices.size());
  return p;
}

// Each iris with the sclera on its side (by the sign of x).
std::vector<std::pair<Part, Part>> eyes(const Mesh& mesh) {
  std::vector<std::pair<Part, Part>> out;
  if (mesh.material_names.empty()) return out;
  std::vector<Part> irises, scleras;
  for (std::size_t i = 0; i < mesh.material_names.size(); ++i) {
    const std::string n = lower(mesh.material_names[i]);
    if (has(n, "cornea")) continue;
    if (has(n, "iris")) irises.push_back(collect_part(mesh, static_cast<Index>(i)));
    if (has(n, "sclera")) scleras.push_back(collect_part(mesh, static_cast<Index>(i)));
  }
  for (const Part& iris : irises) {
    if (iris.vertices.empty()) continue;
    for (const Part& s : scleras)
      if (!s.vertices.empty() && (s.centroid.x() > 0) == (iris.centroid.x() > 0)) {
        out.emplace_back(iris, s);
        break;
      }
  }
  return out;
}

// The eye's axis: from the sclera's centroid through the centroid of the iris' front dome (its
// vertices at least 80 % as far forward, along the first guess sclera -> iris centroid, as the
// front-most one), and the dome's vertices.
struct EyeAxis {
  Eigen::Vector3d centre, gaze;
  std::vector<Index> dome;
};
EyeAxis eye_axis(const Mesh& mesh, const Part& iris, const Part& sclera) {
  EyeAxis a;
  a.centre = sclera.centroid;
  const Eigen::Vector3d guess = (iris.centroid - a.centre).normalized();
  double front = -1e300;
  for (Index v : iris.vertices) front = std::max(front, (mesh.positions.row(v).cast<double>().transpose() - a.centre).dot(guess));
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (Index v : iris.vertices) {
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose() - a.centre;
    if (p.dot(guess) >= 0.8 * front) {
      a.dome.push_back(v);
      sum += p;
    }
  }
  a.gaze = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : guess;
  return a;
}

double cosine_to(const EyeAxis& a, const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = world - a.centre;
  const double n = p.norm();
  return n > 0 ? p.dot(a.gaze) / n : -1.0;
}

void attach_eye_shading(const Mesh& mesh, const EyeTextureParameters& texture, std::vector<SurfaceMaterial>& materials) {
  validate(texture);
  // each eye's frame: the iris ball's centre, the axis through its front dome's centroid
  struct Eye {
    Index iris, sclera;
    EyeShading shading;
  };
  std::vector<Eye> found;
  for (const auto& [iris, sclera] : eyes(mesh)) {
    const EyeAxis a = eye_axis(mesh, iris, sclera);
    if (a.dome.empty()) continue;
    Eye e{iris.material, sclera.material, {}};
    e.shading.centre = iris.centroid;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (Index v : a.dome) sum += mesh.positions.row(v).cast<double>().transpose() - iris.centroid;
    e.shading.axis = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : a.gaze;
    found.push_back(e);
  }
  for (std::size_t k = 0; k < found.size(); ++k) {
    EyeShading& e = found[k].shading;
    // theta = 0 towards the other eye (+X with one), so the pattern turns with the head
    Eigen::Vector3d ref = found.size() == 2 ? Eigen::Vector3d(found[1 - k].shading.centre - e.centre) : Eigen::Vector3d::UnitX();
    ref -= ref.dot(e.axis) * e.axis;
    e.reference = ref.norm() > 1e-9 ? Eigen::Vector3d(ref.normalized()) : e.axis.unitOrthogonal();
    e.texture = texture;
    e.texture.seed = splitmix64(texture.seed + k);  // each eye its own pattern
    e.part = EyeShading::Part::iris;
    materials[static_cast<std::size_t>(found[k].iris)].eye = std::make_shared<const EyeShading>(e);
    e.part = EyeShading::Part::sclera;
    materials[static_cast<std::size_t>(found[k].sclera)].eye = std::make_shared<const EyeShading>(e);
  }
}
}  // namespace

Index split_corneas(Mesh& mesh) {
  Index moved = 0;
  for (const auto& [iris, sclera] : eyes(mesh)) {
    const EyeAxis axis = eye_axis(mesh, iris, sclera);
    double cos_limit = 1.0;  // cosine of the cone's half-angle: the dome's widest vertex
    for (Index v : axis.dome) cos_limit = std::min(cos_limit, cosine_to(axis, mesh.positions.row(v).cast<double>().transpose()));
    const Index cornea = static_cast<Index>(mesh.material_names.size());
    bool any = false;
    for (Index f = 0; f < mesh.face_count(); ++f) {
      if (mesh.face_materials[f] != sclera.material) continue;
      bool inside = true;
      for (Index k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1] && inside; ++k)
        inside = cosine_to(axis, mesh.positions.row(mesh.face_vertices[k]).cast<double>().transpose()) >= cos_limit;
      if (inside) {
        mesh.face_materials[f] = cornea;
        any = true;
        ++moved;
      }
    }
    if (any) mesh.material_names.push_back(mesh.material_names[sclera.material] + "_Cornea");
  }
  return moved;
}

void find_pupil_vertices(const Mesh& mesh, FaceLandmarkVertices& lm) {
  lm.pupil_left = lm.pupil_right = -1;
  for (const auto& [iris, sclera] : eyes(mesh)) {
    const EyeAxis axis = eye_axis(mesh, iris, sclera);
    if (axis.dome.empty()) continue;
    Index best = axis.dome.front();
    double best_cos = -2;
    for (Index v : axis.dome) {  // the dome vertex nearest the axis
      const double c = cosine_to(axis, mesh.positions.row(v).cast<double>().transpose());
      if (c > best_cos) {
        best_cos = c;
        best = v;
      }
    }
    (iris.centroid.x() > 0 ? lm.pupil_left : lm.pupil_right) = best;
  }
}

const std::vector<SegmentClass>& face_segment_classes() {
  static const std::vector<SegmentClass> c = {
      SegmentClass::background, SegmentClass::skin,      SegmentClass::nose,       SegmentClass::right_eye,
      SegmentClass::left_eye,   SegmentClass::right_brow, SegmentClass::left_brow, SegmentClass::right_ear,
      SegmentClass::left_ear,   SegmentClass::mouth_interior, SegmentClass::top_lip, SegmentClass::bottom_lip,
      SegmentClass::neck};
  return c;
}

bool is_skin_segment(SegmentClass c) {
  switch (c) {
    case SegmentClass::skin:
    case SegmentClass::nose:
    case SegmentClass::right_brow:
    case SegmentClass::left_brow:
    case SegmentClass::right_ear:
    case SegmentClass::left_ear:
    case SegmentClass::top_lip:
    case SegmentClass::bottom_lip:
    case SegmentClass::neck: return true;
    default: return false;
  }
}

SegmentClass part_segment_class(const std::string& part) {
  // Face Synthetics' sides are the image's of a frontal view: its right brow and ear are the subject's left
  static const std::map<std::string, SegmentClass> c = {
      {"nose", SegmentClass::nose},         {"top_lip", SegmentClass::top_lip},
      {"bottom_lip", SegmentClass::bottom_lip}, {"brow_right", SegmentClass::left_brow},
      {"brow_left", SegmentClass::right_brow},  {"ear_right", SegmentClass::left_ear},
      {"ear_left", SegmentClass::right_ear},    {"mouth_interior", SegmentClass::mouth_interior},
      {"neck", SegmentClass::neck}};
  const auto it = c.find(part);
  require(it != c.end(), "segmentation: '" + part + "' is not a face part (geometry/face_regions.h face_part_names)");
  return it->second;
}

std::vector<SegmentClass> face_segments(const Mesh& mesh, const std::vector<SurfaceMaterial>& materials,
                                        const FaceRegions& parts) {
  const std::size_t nm = mesh.material_names.empty() ? 1 : mesh.material_names.size();
  require(materials.size() == nm, "segmentation: " + std::to_string(materials.size()) + " materials for a mesh with " +
                                      std::to_string(nm));
  for (const FaceRegion& r : parts.regions)
    require(r.weight.size() == static_cast<std::size_t>(mesh.vertex_count()),
            "segmentation: part '" + r.name + "' has " + std::to_string(r.weight.size()) + " weights for a mesh of " +
                std::to_string(mesh.vertex_count()) + " vertices");
  std::vector<SegmentClass> classes;
  classes.reserve(parts.regions.size());
  for (const FaceRegion& r : parts.regions) classes.push_back(part_segment_class(r.name));
  const std::vector<int> label = face_part_labels(parts);
  std::vector<SegmentClass> out(static_cast<std::size_t>(mesh.face_count()));
  std::vector<int> count(parts.regions.size(), 0);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const SurfaceMaterial& mat = materials[mesh.face_materials.empty() ? 0 : static_cast<std::size_t>(mesh.face_materials[f])];
    out[static_cast<std::size_t>(f)] = mat.segment;
    if (mat.segment != SegmentClass::skin) continue;
    std::fill(count.begin(), count.end(), 0);
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const int l = label[static_cast<std::size_t>(mesh.face_vertices[c])];
      if (l >= 0) ++count[static_cast<std::size_t>(l)];
    }
    // the part most corners belong to, if at least half do (the earlier part on a tie)
    const Index corners = mesh.face_offsets[f + 1] - mesh.face_offsets[f];
    const auto best = std::max_element(count.begin(), count.end());
    if (best != count.end() && 2 * *best >= corners && *best > 0)
      out[static_cast<std::size_t>(f)] = classes[static_cast<std::size_t>(best - count.begin())];
  }
  return out;
}

ImageF bake_eye_albedo(const Mesh& mesh, Index material, const EyeShading& eye, Index size) {
  require(mesh.has_uvs(), "bake eye albedo: the mesh has no UVs");
  require(material >= 0 && static_cast<std::size_t>(material) < mesh.material_names.size(),
          "bake eye albedo: material " + std::to_string(material) + " of a mesh with " +
              std::to_string(mesh.material_names.size()));
  require(size >= 1 && size <= 8192, "bake eye albedo: size must be 1 to 8192; found " + std::to_string(size));
  TexelMapOptions o;
  o.materials = {mesh.material_names[static_cast<std::size_t>(material)]};
  const TexelMap texels(mesh, size, size, o);
  const ImageF positions = texels.bake(mesh.positions.cast<float>());
  ImageF out(size, size, 3, ColorSpace::linear, 0.0f);
  for (std::size_t i = 0; i < static_cast<std::size_t>(size) * size; ++i) {
    if (texels.coverage()[i] == TexelMap::empty) continue;
    const Eigen::Vector3d p(positions.pixels[3 * i], positions.pixels[3 * i + 1], positions.pixels[3 * i + 2]);
    const Eigen::Vector3f a = eye.albedo(p);
    for (int c = 0; c < 3; ++c) out.pixels[3 * i + c] = a[c];
  }
  return out;
}

}  // namespace furrow
