#include <furrow/io/mesh_io.h>

#include <furrow/core/error.h>
#include <furrow/io/gltf.h>
#include <furrow/io/obj.h>

#include <cctype>
#include <system_error>

namespace furrow {

Mesh read_mesh(const std::filesystem::path& path, const std::string& gltf_mesh) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".obj") return read_obj(path);
  if (ext == ".gltf" || ext == ".glb") return read_gltf(path, {gltf_mesh}).mesh;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError("cannot open " + path.string() + ": no such file");
  throw InvalidInput(path.string() + ": unknown mesh format '" + ext + "'; expected .obj, .gltf or .glb");
}

}  // namespace furrow
