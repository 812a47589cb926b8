#include <furrow/core/error.h>
#include <furrow/core/mesh.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace furrow {
namespace {

std::string vec3(float x, float y, float z) {
  std::ostringstream s;
  s << "(" << x << ", " << y << ", " << z << ")";
  return s.str();
}

}  // namespace

void validate_positions(PositionsRef positions, Index vertex_count, const std::string& what) {
  if (positions.rows() != vertex_count) {
    throw InvalidInput(what + " has " + std::to_string(positions.rows()) + " vertices; expected " +
                       std::to_string(vertex_count));
  }
  for (Index v = 0; v < vertex_count; ++v) {
    const float x = positions(v, 0), y = positions(v, 1), z = positions(v, 2);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      throw InvalidInput(what + ": vertex " + std::to_string(v) + " has a non-finite coordinate " +
                         vec3(x, y, z));
    }
  }
}

void validate(const Mesh& mesh, const std::string& what) {
  const Index nv = mesh.vertex_count();
  require(nv > 0, what + " has no vertices");
  require(mesh.face_offsets.size() >= 2, what + " has no faces");
  require(mesh.face_offsets.front() == 0, what + ": face_offsets must start at 0");
  require(static_cast<std::size_t>(mesh.face_offsets.back()) == mesh.face_vertices.size(),
          what + ": face_offsets ends at " + std::to_string(mesh.face_offsets.back()) + " but there are " +
              std::to_string(mesh.face_vertices.size()) + " corners");
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index n = mesh.face_size(f);
    if (n < 3) {
      throw InvalidInput(what + ": face " + std::to_string(f) + " has " + std::to_string(n) +
                         " corners; a face needs at least 3");
    }
  }
  for (Index c = 0; c < mesh.corner_count(); ++c) {
    const Index v = mesh.face_vertices[c];
    if (v < 0 || v >= nv) {
      // Find the face for the message.
      Index f = 0;
      while (mesh.face_offsets[f + 1] <= c) ++f;
      throw InvalidInput(what + ": face " + std::to_string(f) + " uses vertex " + std::to_string(v) +
                         "; the mesh has " + std::to_string(nv) + " vertices");
    }
  }
  validate_positions(mesh.positions, nv, what);
  if (!mesh.face_uvs.empty()) {
    require(mesh.face_uvs.size() == mesh.face_vertices.size(),
            what + " has " + std::to_string(mesh.face_uvs.size()) + " UV corners for " +
                std::to_string(mesh.face_vertices.size()) + " corners");
    const Index nuv = static_cast<Index>(mesh.uvs.rows());
    for (Index c = 0; c < mesh.corner_count(); ++c) {
      const Index t = mesh.face_uvs[c];
      if (t < 0 || t >= nuv) {
        throw InvalidInput(what + ": corner " + std::to_string(c) + " uses texture coordinate " +
                           std::to_string(t) + "; the mesh has " + std::to_string(nuv));
      }
    }
    for (Index t = 0; t < nuv; ++t) {
      if (!std::isfinite(mesh.uvs(t, 0)) || !std::isfinite(mesh.uvs(t, 1))) {
        throw InvalidInput(what + ": texture coordinate " + std::to_string(t) + " is not finite");
      }
    }
  }
  if (!mesh.face_materials.empty()) {
    require(static_cast<Index>(mesh.face_materials.size()) == mesh.face_count(),
            what + " has " + std::to_string(mesh.face_materials.size()) + " face materials for " +
                std::to_string(mesh.face_count()) + " faces");
    for (Index f = 0; f < mesh.face_count(); ++f) {
      const Index m = mesh.face_materials[f];
      if (m < -1 || m >= static_cast<Index>(mesh.material_names.size())) {  // message built only on failure
        throw InvalidInput(what + ": face " + std::to_string(f) + " uses material " + std::to_string(m) +
                           "; there are " + std::to_string(mesh.material_names.size()));
      }
    }
  }
}

bool same_faces(const Mesh& a, const Mesh& b) {
  return a.face_offsets == b.face_offsets && a.face_vertices == b.face_vertices;
}

void require_same_faces(const Mesh& a, const Mesh& b, const std::string& a_name, const std::string& b_name) {
  if (a.face_count() != b.face_count()) {
    throw InvalidInput(b_name + " has " + std::to_string(b.face_count()) + " faces; " + a_name + " has " +
                       std::to_string(a.face_count()));
  }
  for (Index f = 0; f < a.face_count(); ++f) {
    const Index na = a.face_size(f), nb = b.face_size(f);
    if (na != nb) {
      throw InvalidInput("face " + std::to_string(f) + " has " + std::to_string(nb) + " corners in " + b_name +
                         " but " + std::to_string(na) + " in " + a_name);
    }
    for (Index k = 0; k < na; ++k) {
      const Index va = a.face_vertices[a.face_offsets[f] + k];
      const Index vb = b.face_vertices[b.face_offsets[f] + k];
      if (va != vb) {
        throw InvalidInput("face " + std::to_string(f) + " corner " + std::to_string(k) + " is vertex " +
                           std::to_string(vb) + " in " + b_name + " but vertex " + std::to_string(va) + " in " +
                           a_name + ": the meshes must share topology");
      }
    }
  }
}

std::vector<std::uint8_t> material_faces(const Mesh& mesh, const std::vector<std::string>& materials) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(mesh.face_count()), materials.empty() ? 1 : 0);
  if (materials.empty()) return out;
  std::vector<char> use(mesh.material_names.size(), 0);
  for (const std::string& name : materials) {
    const auto it = std::find(mesh.material_names.begin(), mesh.material_names.end(), name);
    if (it == mesh.material_names.end()) {
      std::string names;
      for (const auto& n : mesh.material_names) names += (names.empty() ? "" : ", ") + n;
      throw InvalidInput("the mesh has no material '" + name + "' (materials: " + (names.empty() ? "none" : names) + ")");
    }
    use[static_cast<std::size_t>(it - mesh.material_names.begin())] = 1;
  }
  if (mesh.face_materials.empty()) return out;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index m = mesh.face_materials[f];
    out[static_cast<std::size_t>(f)] = m >= 0 && use[static_cast<std::size_t>(m)];
  }
  return out;
}

std::vector<Index> material_vertices(const Mesh& mesh, const std::vector<std::string>& materials) {
  const std::vector<std::uint8_t> faces = material_faces(mesh, materials);
  std::vector<char> in(static_cast<std::size_t>(mesh.vertex_count()), 0);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!faces[static_cast<std::size_t>(f)]) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) in[static_cast<std::size_t>(mesh.face_vertices[c])] = 1;
  }
  std::vector<Index> out;
  for (Index v = 0; v < mesh.vertex_count(); ++v)
    if (in[static_cast<std::size_t>(v)]) out.push_back(v);
  return out;
}

Index fan_triangle_count(const Mesh& mesh) {
  Index n = 0;
  for (Index f = 0; f < mesh.face_count(); ++f) n += mesh.face_size(f) - 2;
  return n;
}

}  // namespace furrow
