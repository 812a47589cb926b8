#include <furrow/core/error.h>
#include <furrow/core/mesh.h>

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

}  // namespace furrow
