#include <furrow/core/error.h>
#include <furrow/io/ply.h>

#include <cstring>
#include <string>
#include <vector>

namespace furrow {

void write_ply(const std::filesystem::path& path, const Mesh& topology, PositionsRef positions,
               const ColorsU8& colors, Overwrite overwrite) {
  const Index nv = topology.vertex_count();
  validate(topology, "mesh to write");
  validate_positions(positions, nv, "positions to write");
  require(colors.rows() == nv, "got " + std::to_string(colors.rows()) + " vertex colours for " + std::to_string(nv) +
                                   " vertices");
  for (Index f = 0; f < topology.face_count(); ++f) {
    require(topology.face_size(f) <= 255,
            [&] { return "face " + std::to_string(f) + " has more than 255 corners; PLY lists cannot hold it"; });
  }
  write_file_atomically(path, overwrite, [&](std::ostream& out) {
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by furrow\n";
    header += "element vertex " + std::to_string(nv) + "\n";
    header += "property float x\nproperty float y\nproperty float z\n";
    header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    header += "element face " + std::to_string(topology.face_count()) + "\n";
    header += "property list uchar int vertex_indices\nend_header\n";
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    std::vector<char> buf;
    buf.reserve(static_cast<std::size_t>(nv) * 15);
    for (Index v = 0; v < nv; ++v) {
      float xyz[3] = {positions(v, 0), positions(v, 1), positions(v, 2)};
      const char* p = reinterpret_cast<const char*>(xyz);
      buf.insert(buf.end(), p, p + 12);
      buf.push_back(static_cast<char>(colors(v, 0)));
      buf.push_back(static_cast<char>(colors(v, 1)));
      buf.push_back(static_cast<char>(colors(v, 2)));
    }
    for (Index f = 0; f < topology.face_count(); ++f) {
      buf.push_back(static_cast<char>(topology.face_size(f)));
      for (Index c = topology.face_offsets[f]; c < topology.face_offsets[f + 1]; ++c) {
        const std::int32_t idx = topology.face_vertices[c];
        const char* p = reinterpret_cast<const char*>(&idx);
        buf.insert(buf.end(), p, p + 4);
      }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  });
}

}  // namespace furrow
