#include <furrow/core/error.h>
#include <furrow/io/gltf.h>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <fstream>

namespace furrow {
namespace {

// Images are not needed for meshes: keep tinygltf from decoding them.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                void*) {
  return true;
}

struct Reader {
  const tinygltf::Model& model;
  const std::string& file;

  [[noreturn]] void fail(const std::string& what) const { throw InvalidInput(file + ": " + what); }

  // Bytes of a buffer view, checked against its buffer.
  const unsigned char* view_data(int view_index, std::size_t offset, std::size_t needed, std::size_t& stride_io,
                                 const std::string& what) const {
    if (view_index < 0 || view_index >= static_cast<int>(model.bufferViews.size())) {
      fail(what + " refers to buffer view " + std::to_string(view_index) + ", which does not exist");
    }
    const tinygltf::BufferView& view = model.bufferViews[view_index];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) {
      fail("buffer view " + std::to_string(view_index) + " refers to a missing buffer");
    }
    const auto& buffer = model.buffers[view.buffer].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
      fail("buffer view " + std::to_string(view_index) + " lies outside its buffer");
    }
    if (view.byteStride != 0) stride_io = view.byteStride;
    if (offset > view.byteLength || needed > view.byteLength - offset) {
      fail(what + " needs " + std::to_string(needed) + " bytes at offset " + std::to_string(offset) +
           " of a " + std::to_string(view.byteLength) + "-byte buffer view");
    }
    return buffer.data() + view.byteOffset + offset;
  }

  static double component(const unsigned char* p, int type, bool normalized) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const auto v = static_cast<std::int8_t>(*p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      default: return std::nan("");
    }
  }

  // Reads an accessor as doubles, `components` per element (checked against its type), with sparse
  // substitution.
  std::vector<double> accessor(int index, int components, const std::string& what) const {
    if (index < 0 || index >= static_cast<int>(model.accessors.size())) {
      fail(what + " refers to accessor " + std::to_string(index) + ", which does not exist");
    }
    const tinygltf::Accessor& acc = model.accessors[index];
    const int ncomp = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
    const int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
    if (ncomp != components) {
      fail(what + " (accessor " + std::to_string(index) + ") has " + std::to_string(ncomp) +
           " components per element; expected " + std::to_string(components));
    }
    if (csize <= 0 || acc.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE) {
      fail(what + " (accessor " + std::to_string(index) + ") has an unsupported component type");
    }
    if (acc.count > (std::size_t{1} << 28)) fail(what + " has an implausible element count " + std::to_string(acc.count));
    std::vector<double> out(acc.count * components, 0.0);
    if (acc.bufferView >= 0 && acc.count > 0) {
      std::size_t stride = static_cast<std::size_t>(csize) * components;
      const std::size_t elem = stride;
      // First pass to learn the stride, then the real bound.
      view_data(acc.bufferView, acc.byteOffset, 0, stride, what);
      if (stride < elem) fail(what + " has a byte stride smaller than its element");
      const std::size_t needed = stride * (acc.count - 1) + elem;
      const unsigned char* base = view_data(acc.bufferView, acc.byteOffset, needed, stride, what);
      for (std::size_t i = 0; i < acc.count; ++i) {
        for (int c = 0; c < components; ++c) {
          out[i * components + c] = component(base + i * stride + c * csize, acc.componentType, acc.normalized);
        }
      }
    }
    if (acc.sparse.isSparse && acc.sparse.count > 0) {
      const std::size_t count = static_cast<std::size_t>(acc.sparse.count);
      if (count > acc.count) fail(what + " has more sparse entries than elements");
      const int itype = acc.sparse.indices.componentType;
      const int isize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(itype));
      if (isize <= 0 || itype == TINYGLTF_COMPONENT_TYPE_FLOAT) fail(what + " has invalid sparse index type");
      std::size_t istride = static_cast<std::size_t>(isize);
      const unsigned char* idx = view_data(acc.sparse.indices.bufferView, acc.sparse.indices.byteOffset,
                                           count * isize, istride, what + " sparse indices");
      std::size_t vstride = static_cast<std::size_t>(csize) * components;
      const unsigned char* val = view_data(acc.sparse.values.bufferView, acc.sparse.values.byteOffset,
                                           count * vstride, vstride, what + " sparse values");
      for (std::size_t k = 0; k < count; ++k) {
        const double target = component(idx + k * isize, itype, false);
        if (!(target >= 0 && target < static_cast<double>(acc.count))) fail(what + " has a sparse index out of range");
        const std::size_t i = static_cast<std::size_t>(target);
        for (int c = 0; c < components; ++c) {
          out[i * components + c] =
              component(val + k * components * csize + c * csize, acc.componentType, acc.normalized);
        }
      }
    }
    for (double v : out) {
      if (!std::isfinite(v)) fail(what + " (accessor " + std::to_string(index) + ") has a non-finite value");
    }
    return out;
  }
};

// The JSON part of a .gltf or .glb file, or null when it cannot be found (tinygltf then reports).
nlohmann::json gltf_json(const std::filesystem::path& path, bool binary) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string text;
  if (binary) {
    if (bytes.size() < 20) return nullptr;
    std::uint32_t length = 0, type = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    std::memcpy(&type, bytes.data() + 16, 4);
    if (type != 0x4E4F534Au || length > bytes.size() - 20) return nullptr;
    text = bytes.substr(20, length);
  } else {
    text = std::move(bytes);
  }
  return nlohmann::json::parse(text, nullptr, false);
}

}  // namespace

GltfMesh read_gltf(const std::filesystem::path& path, const GltfReadOptions& options) {
  const std::string file = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(file + " is a directory; expected a glTF file");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw IoError("cannot open " + file + ": no such file or not readable");
  char magic[4] = {0, 0, 0, 0};
  probe.read(magic, 4);
  const bool binary = probe.gcount() == 4 && std::memcmp(magic, "glTF", 4) == 0;
  probe.close();

  // Required extensions first: files that need a decoder furrow lacks (meshopt, Draco, KTX2) would
  // otherwise fail later with a message about buffer sizes.
  if (const nlohmann::json j = gltf_json(path, binary); j.is_object()) {
    const auto it = j.find("extensionsRequired");
    if (it != j.end() && it->is_array() && !it->empty()) {
      std::string list;
      for (const auto& e : *it) list += (list.empty() ? "" : ", ") + (e.is_string() ? e.get<std::string>() : e.dump());
      throw InvalidInput(file + " requires the glTF extension(s) " + list +
                         ", which furrow does not decode; write a plain copy first (e.g. gltf-transform copy)");
    }
  }

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, file)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, file);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    for (char& c : err) if (c == '\n') c = ' ';
    throw InvalidInput(file + ": not a readable glTF file (" + (err.empty() ? "unknown error" : err) + ")");
  }
  if (!model.extensionsRequired.empty()) {
    throw InvalidInput(file + " requires the glTF extension(s) " + model.extensionsRequired.front() +
                       ", which furrow does not decode; write a plain copy first (e.g. gltf-transform copy)");
  }

  const Reader r{model, file};
  // A mesh's name, or the name of the first node that instances it when the mesh has none.
  // Exporters often leave the mesh and its node unnamed under a named parent (facecap): use the
  // closest named node on the way up.
  auto mesh_name = [&](std::size_t m) -> std::string {
    if (!model.meshes[m].name.empty()) return model.meshes[m].name;
    for (std::size_t n = 0; n < model.nodes.size(); ++n) {
      if (model.nodes[n].mesh != static_cast<int>(m)) continue;
      int current = static_cast<int>(n);
      for (std::size_t depth = 0; depth <= model.nodes.size() && current >= 0; ++depth) {
        if (!model.nodes[current].name.empty()) return model.nodes[current].name;
        int parent = -1;
        for (std::size_t p = 0; p < model.nodes.size() && parent < 0; ++p) {
          for (int child : model.nodes[p].children) {
            if (child == current) { parent = static_cast<int>(p); break; }
          }
        }
        current = parent;
      }
    }
    return "mesh_" + std::to_string(m);
  };
  int mesh_index = -1;
  if (!options.mesh_name.empty()) {
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
      if (mesh_name(m) == options.mesh_name) { mesh_index = static_cast<int>(m); break; }
    }
    if (mesh_index < 0) {
      std::string names;
      for (std::size_t m = 0; m < model.meshes.size(); ++m) names += (names.empty() ? "" : ", ") + mesh_name(m);
      r.fail("has no mesh named '" + options.mesh_name + "' (meshes: " + names + ")");
    }
  } else {
    for (std::size_t m = 0; m < model.meshes.size() && mesh_index < 0; ++m) {
      for (const auto& prim : model.meshes[m].primitives) {
        if (!prim.targets.empty()) { mesh_index = static_cast<int>(m); break; }
      }
    }
    if (mesh_index < 0 && !model.meshes.empty()) mesh_index = 0;
  }
  if (mesh_index < 0) r.fail("has no meshes");
  const tinygltf::Mesh& gm = model.meshes[mesh_index];
  if (gm.primitives.empty()) r.fail("mesh '" + mesh_name(static_cast<std::size_t>(mesh_index)) + "' has no primitives");

  GltfMesh out;
  out.name = mesh_name(static_cast<std::size_t>(mesh_index));
  std::size_t target_count = gm.primitives.front().targets.size();
  std::vector<float> positions, uvs;
  std::vector<std::vector<float>> deltas(target_count);
  bool all_uvs = true;
  for (std::size_t p = 0; p < gm.primitives.size(); ++p) {
    const auto& prim = gm.primitives[p];
    const std::string pname = "mesh '" + out.name + "' primitive " + std::to_string(p);
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
      r.fail(pname + " has mode " + std::to_string(prim.mode) + "; furrow reads triangle lists only");
    }
    if (prim.targets.size() != target_count) r.fail(pname + " has a different number of morph targets");
    const auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) r.fail(pname + " has no POSITION attribute");
    const std::vector<double> pos = r.accessor(pos_it->second, 3, pname + " POSITION");
    const std::size_t nv = pos.size() / 3;
    const Index base = static_cast<Index>(positions.size() / 3);
    for (double v : pos) positions.push_back(static_cast<float>(v));
    const auto uv_it = prim.attributes.find("TEXCOORD_0");
    if (uv_it != prim.attributes.end()) {
      const std::vector<double> uv = r.accessor(uv_it->second, 2, pname + " TEXCOORD_0");
      if (uv.size() / 2 != nv) r.fail(pname + " TEXCOORD_0 has a different count than POSITION");
      for (std::size_t i = 0; i < nv; ++i) {
        uvs.push_back(static_cast<float>(uv[2 * i]));
        uvs.push_back(static_cast<float>(1.0 - uv[2 * i + 1]));
      }
    } else {
      all_uvs = false;
    }
    std::vector<double> indices;
    if (prim.indices >= 0) {
      indices = r.accessor(prim.indices, 1, pname + " indices");
    } else {
      indices.resize(nv);
      for (std::size_t i = 0; i < nv; ++i) indices[i] = static_cast<double>(i);
    }
    if (indices.size() % 3 != 0) r.fail(pname + " has " + std::to_string(indices.size()) + " indices, not a multiple of 3");
    for (double idx : indices) {
      if (!(idx >= 0 && idx < static_cast<double>(nv))) {
        r.fail(pname + " uses vertex " + std::to_string(static_cast<long long>(idx)) + "; it has " + std::to_string(nv));
      }
      out.mesh.face_vertices.push_back(base + static_cast<Index>(idx));
      if (out.mesh.face_vertices.size() % 3 == 0) {
        out.mesh.face_offsets.push_back(static_cast<Index>(out.mesh.face_vertices.size()));
      }
    }
    for (std::size_t t = 0; t < target_count; ++t) {
      const auto it = prim.targets[t].find("POSITION");
      if (it == prim.targets[t].end()) {
        deltas[t].insert(deltas[t].end(), 3 * nv, 0.0f);
        continue;
      }
      const std::vector<double> d = r.accessor(it->second, 3, pname + " morph target " + std::to_string(t));
      if (d.size() != pos.size()) r.fail(pname + " morph target " + std::to_string(t) + " has a different count than POSITION");
      for (double v : d) deltas[t].push_back(static_cast<float>(v));
    }
  }
  const Index nv = static_cast<Index>(positions.size() / 3);
  out.mesh.positions = Eigen::Map<const MatrixX3fR>(positions.data(), nv, 3);
  if (all_uvs && !uvs.empty()) {
    out.mesh.uvs = Eigen::Map<const MatrixX2fR>(uvs.data(), nv, 2);
    out.mesh.face_uvs = out.mesh.face_vertices;
  }
  validate(out.mesh, file + " mesh '" + out.name + "'");

  // Target names (a common convention: mesh.extras.targetNames).
  std::vector<std::string> names(target_count);
  if (gm.extras.IsObject() && gm.extras.Has("targetNames")) {
    const tinygltf::Value& tn = gm.extras.Get("targetNames");
    if (tn.IsArray()) {
      for (std::size_t t = 0; t < target_count && t < tn.ArrayLen(); ++t) {
        if (tn.Get(static_cast<int>(t)).IsString()) names[t] = tn.Get(static_cast<int>(t)).Get<std::string>();
      }
    }
  }
  for (std::size_t t = 0; t < target_count; ++t) {
    MorphTarget mt;
    mt.name = names[t].empty() ? "target_" + std::to_string(t) : names[t];
    mt.position_deltas = Eigen::Map<const MatrixX3fR>(deltas[t].data(), nv, 3);
    out.targets.push_back(std::move(mt));
  }
  out.default_weights = VectorXf::Zero(static_cast<Eigen::Index>(target_count));
  for (std::size_t t = 0; t < target_count && t < gm.weights.size(); ++t) {
    out.default_weights[static_cast<Eigen::Index>(t)] = static_cast<float>(gm.weights[t]);
  }

  // Weight animations of every node that instances this mesh.
  for (const auto& anim : model.animations) {
    for (const auto& ch : anim.channels) {
      if (ch.target_path != "weights") continue;
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(model.nodes.size())) continue;
      if (model.nodes[ch.target_node].mesh != mesh_index) continue;
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(anim.samplers.size())) {
        r.fail("animation '" + anim.name + "' refers to a missing sampler");
      }
      const auto& sampler = anim.samplers[ch.sampler];
      MorphAnimation ma;
      ma.name = anim.name;
      ma.interpolation = sampler.interpolation.empty() ? "LINEAR" : sampler.interpolation;
      const std::vector<double> times = r.accessor(sampler.input, 1, "animation '" + anim.name + "' times");
      const std::vector<double> values = r.accessor(sampler.output, 1, "animation '" + anim.name + "' weights");
      const std::size_t keys = times.size();
      const std::size_t per_key = ma.interpolation == "CUBICSPLINE" ? 3 * target_count : target_count;
      if (target_count == 0 || values.size() != keys * per_key) {
        r.fail("animation '" + anim.name + "' has " + std::to_string(values.size()) + " weights for " +
               std::to_string(keys) + " keys and " + std::to_string(target_count) + " targets");
      }
      ma.times.assign(times.begin(), times.end());
      ma.weights.resize(static_cast<Eigen::Index>(keys), static_cast<Eigen::Index>(target_count));
      const std::size_t skip = ma.interpolation == "CUBICSPLINE" ? target_count : 0;  // the value, not a tangent
      for (std::size_t k = 0; k < keys; ++k) {
        for (std::size_t t = 0; t < target_count; ++t) {
          ma.weights(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(t)) =
              static_cast<float>(values[k * per_key + skip + t]);
        }
      }
      out.animations.push_back(std::move(ma));
    }
  }
  return out;
}

Index find_morph_target(const GltfMesh& mesh, const std::string& name) {
  std::string names;
  for (std::size_t t = 0; t < mesh.targets.size(); ++t) {
    if (mesh.targets[t].name == name) return static_cast<Index>(t);
    names += (t ? ", " : "") + mesh.targets[t].name;
  }
  throw InvalidInput("mesh '" + mesh.name + "' has no morph target '" + name + "'" +
                     (names.empty() ? std::string(" (it has no morph targets)") : " (targets: " + names + ")"));
}

MatrixX3fR morph_positions(const GltfMesh& mesh, const VectorXf& weights) {
  require(weights.size() == static_cast<Eigen::Index>(mesh.targets.size()),
          "got " + std::to_string(weights.size()) + " morph weights for " + std::to_string(mesh.targets.size()) +
              " targets");
  MatrixX3fR out = mesh.mesh.positions;
  for (std::size_t t = 0; t < mesh.targets.size(); ++t) {
    const float w = weights[static_cast<Eigen::Index>(t)];
    require(std::isfinite(w), [&] { return "morph weight " + std::to_string(t) + " is not finite"; });
    if (w != 0.0f) out += w * mesh.targets[t].position_deltas;
  }
  return out;
}

MatrixX3fR animation_frame_positions(const GltfMesh& mesh, Index frame, Index animation) {
  require(animation >= 0 && animation < static_cast<Index>(mesh.animations.size()),
          "mesh '" + mesh.name + "' has " + std::to_string(mesh.animations.size()) +
              " weight animations; asked for animation " + std::to_string(animation));
  const MorphAnimation& a = mesh.animations[animation];
  require(frame >= 0 && frame < static_cast<Index>(a.times.size()),
          "animation '" + a.name + "' has " + std::to_string(a.times.size()) + " frames (0.." +
              std::to_string(static_cast<long long>(a.times.size()) - 1) + "); asked for frame " + std::to_string(frame));
  return morph_positions(mesh, a.weights.row(frame).transpose());
}

}  // namespace furrow
