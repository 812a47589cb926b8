#include <furrow/io/face_model_io.h>

#include <furrow/core/error.h>
#include <furrow/io/npy.h>
#include <furrow/io/obj.h>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>

namespace furrow {
namespace fs = std::filesystem;
namespace {

std::string read_bytes(const fs::path& path, const char* what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(std::string(what) + " " + path.string() + " does not exist");
  if (fs::is_directory(path, ec)) throw IoError(std::string(what) + " " + path.string() + " is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + path.string());
  return s.str();
}

std::string identity_file(Index k) {
  std::ostringstream s;
  s << "identity" << std::setw(3) << std::setfill('0') << k << ".obj";
  return s.str();
}

bool is_identity_file(const std::string& name) {
  return name.size() == 15 && name.rfind("identity", 0) == 0 && name.substr(11) == ".obj" &&
         std::all_of(name.begin() + 8, name.begin() + 11, [](char c) { return c >= '0' && c <= '9'; });
}

constexpr const char* kIctNeutral = "generic_neutral_mesh.obj";

}  // namespace

FaceModel read_ict_face_model(const fs::path& folder, const IctModelOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw IoError("ICT-FaceKit model folder " + folder.string() + " does not exist");
  const std::string where = "ICT-FaceKit folder " + folder.string();
  const fs::path neutral_path = folder / kIctNeutral;
  require(fs::exists(neutral_path, ec), where + " has no " + kIctNeutral + " (the neutral mesh)");

  // Identity modes: the .npy of their positions when given, else identity000.obj, identity001.obj, ...
  // up to the first gap, which must be the end.
  const bool from_npy = !options.identity_modes_file.empty();
  NpyArray npy;
  Index found = 0;
  if (from_npy) {
    npy = read_npy(options.identity_modes_file);
    require(npy.shape.size() == 3 && npy.shape[2] == 3, [&] {
      std::string shape;
      for (std::size_t d : npy.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
      return options.identity_modes_file.string() + ": shape (" + shape +
             "); expected (modes, vertices, 3): each identity mode's vertex positions";
    });
    found = static_cast<Index>(npy.shape[0]);
  } else {
    while (fs::exists(folder / identity_file(found), ec)) ++found;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
      const std::string name = e.path().filename().string();
      if (!is_identity_file(name)) continue;
      const Index k = std::stoi(name.substr(8, 3));
      require(k < found, where + ": " + name + " exists but " + identity_file(found) +
                             " is missing; identity modes must be numbered from 000 without gaps");
    }
  }
  const std::string modes_source = from_npy ? options.identity_modes_file.string() : where;
  Index modes = found;
  if (options.identity_modes >= 0) {
    require(options.identity_modes <= found, modes_source + " has " + std::to_string(found) + " identity modes" +
                                                 (from_npy ? std::string() : " (" + identity_file(0) + " ...)") +
                                                 "; asked for " + std::to_string(options.identity_modes));
    modes = options.identity_modes;
  }

  // Expressions: the list asked for, else vertex_indices.json's, else every other OBJ by name.
  std::vector<std::string> expressions = options.expressions;
  std::string listed_in;
  if (expressions.empty()) {
    const fs::path indices = folder / "vertex_indices.json";
    if (fs::exists(indices, ec)) {
      listed_in = "vertex_indices.json";
      const std::string text = read_bytes(indices, "vertex index file");
      try {
        const auto j = nlohmann::json::parse(text);
        for (const auto& n : j.at("expressions")) expressions.push_back(n.get<std::string>());
      } catch (const nlohmann::json::exception& e) {
        throw InvalidInput(indices.string() + ": expected a JSON object with an 'expressions' list of names (" +
                           e.what() + ")");
      }
    } else {
      for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        if (e.path().extension() != ".obj" || name == kIctNeutral || is_identity_file(name)) continue;
        expressions.push_back(e.path().stem().string());
      }
      std::sort(expressions.begin(), expressions.end());
    }
  }
  for (const std::string& x : expressions) {
    require(fs::exists(folder / (x + ".obj"), ec),
            where + ": expression '" + x + "'" + (listed_in.empty() ? "" : " (listed in " + listed_in + ")") +
                " has no file " + x + ".obj");
  }

  // Read every OBJ, in parallel.
  std::vector<fs::path> paths = {neutral_path};
  std::vector<std::string> identity_names;
  for (Index k = 0; k < modes; ++k) {
    if (!from_npy) paths.push_back(folder / identity_file(k));
    identity_names.push_back(identity_file(k).substr(0, 11));
  }
  const Index obj_modes = from_npy ? 0 : modes;
  for (const std::string& x : expressions) paths.push_back(folder / (x + ".obj"));
  std::vector<Mesh> meshes(paths.size());
  std::exception_ptr error;
  std::size_t error_index = paths.size();
  std::mutex mutex;
  tbb::parallel_for(std::size_t(0), paths.size(), [&](std::size_t i) {
    try {
      meshes[i] = read_obj(paths[i]);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (i < error_index) {  // report the first file in order, whatever the threads did
        error_index = i;
        error = std::current_exception();
      }
    }
  });
  if (error) std::rethrow_exception(error);

  const Mesh& neutral = meshes[0];
  std::vector<MatrixX3fR> id_shapes, ex_shapes;
  for (std::size_t i = 1; i < meshes.size(); ++i) {
    const std::string name = paths[i].filename().string();
    if (meshes[i].vertex_count() != neutral.vertex_count()) {
      throw InvalidInput(where + ": " + name + " has " + std::to_string(meshes[i].vertex_count()) +
                         " vertices; the neutral " + kIctNeutral + " has " + std::to_string(neutral.vertex_count()));
    }
    require_same_faces(neutral, meshes[i], kIctNeutral, name);
    (i <= static_cast<std::size_t>(obj_modes) ? id_shapes : ex_shapes).push_back(std::move(meshes[i].positions));
    meshes[i] = Mesh();
  }
  if (from_npy) {
    const Index nv = neutral.vertex_count();
    require(static_cast<Index>(npy.shape[1]) == nv, [&] {
      return options.identity_modes_file.string() + " holds modes of " + std::to_string(npy.shape[1]) +
             " vertices; the neutral " + kIctNeutral + " has " + std::to_string(nv);
    });
    for (Index k = 0; k < modes; ++k) {
      MatrixX3fR shape(nv, 3);
      std::memcpy(shape.data(), npy.data.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(nv) * 3,
                  sizeof(float) * static_cast<std::size_t>(nv) * 3);
      require(shape.allFinite(), [&] {
        return options.identity_modes_file.string() + ": identity mode " + std::to_string(k) + " has a non-finite coordinate";
      });
      id_shapes.push_back(std::move(shape));
    }
    npy = NpyArray();
  }
  FaceModel m = FaceModel::from_shapes(std::move(meshes[0]), identity_names, id_shapes, expressions, ex_shapes);
  m.source = where + " (" + std::to_string(modes) + " identity modes" +
             (from_npy ? " from " + options.identity_modes_file.string() : std::string()) + ", " +
             std::to_string(expressions.size()) + " expressions)";
  m.unit = "cm";
  return m;
}

FaceModel read_gltf_face_model(const fs::path& path, const GltfReadOptions& options) {
  GltfMesh g = read_gltf(path, options);
  require(!g.targets.empty(), path.string() + ": mesh '" + g.name + "' has no morph targets; a face model needs them");
  std::vector<std::string> names;
  std::vector<MatrixX3fR> deltas;
  for (MorphTarget& t : g.targets) {
    names.push_back(t.name);
    deltas.push_back(std::move(t.position_deltas));
  }
  FaceModel m = FaceModel::from_deltas(std::move(g.mesh), {}, {}, names, deltas);
  m.source = "glTF " + path.string() + " mesh '" + g.name + "' (" + std::to_string(names.size()) + " morph targets)";
  return m;
}

namespace {

// A bounds-checked little-endian reader over a cereal binary archive.
class Archive {
public:
  Archive(std::string bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}
  template <typename T>
  T read(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  // An Eigen matrix as eos writes it: int32 rows, int32 cols, rows * cols floats (column-major).
  Eigen::MatrixXf matrix(const char* what) {
    const std::size_t start = at_;
    const auto rows = read<std::int32_t>(what), cols = read<std::int32_t>(what);
    if (rows < 0 || cols < 0 || (rows > 0 && cols > 0 && static_cast<std::uint64_t>(rows) * cols > (1u << 30))) {
      fail(start, std::string(what) + ": matrix size " + std::to_string(rows) + " x " + std::to_string(cols) +
                      " is not plausible");
    }
    // The file must hold the values before anything is allocated for them (a 300-byte file may claim
    // a 2 GB matrix: found by face_model_fuzz).
    const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * sizeof(float);
    need(n, what);
    Eigen::MatrixXf m(rows, cols);
    if (n > 0) std::memcpy(m.data(), bytes_.data() + at_, n);  // an empty matrix has no data pointer
    at_ += n;
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      if (!std::isfinite(m.data()[i])) fail(start, std::string(what) + " has a non-finite value at entry " + std::to_string(i));
    }
    return m;
  }
  std::uint64_t count(const char* what, std::uint64_t max) {
    const std::size_t start = at_;
    const auto n = read<std::uint64_t>(what);
    if (n > max) fail(start, std::string(what) + ": count " + std::to_string(n) + " is not plausible");
    return n;
  }
  std::string string(const char* what) {
    const std::uint64_t n = count(what, 4096);
    need(n, what);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  // Fails unless `items` records of `record_bytes` each are left: a count read from the file is
  // checked against the file's size before anything is allocated for it.
  void expect_records(std::uint64_t items, std::size_t record_bytes, const char* what) const {
    const std::uint64_t left = bytes_.size() - at_;
    if (items > left / record_bytes) {
      fail(at_, std::string("file ends inside ") + what + " (" + std::to_string(items) + " of " +
                    std::to_string(record_bytes) + " bytes each need " + std::to_string(items * record_bytes) +
                    " bytes, has " + std::to_string(left) + ")");
    }
  }
  bool at_end() const { return at_ == bytes_.size(); }
  std::size_t offset() const { return at_; }
  std::size_t size() const { return bytes_.size(); }
  [[noreturn]] void fail(std::size_t at, const std::string& message) const {
    throw InvalidInput(name_ + " at byte " + std::to_string(at) + ": " + message);
  }

private:
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - at_ < n) {
      fail(at_, std::string("file ends inside ") + what + " (needs " + std::to_string(n) + " more bytes, has " +
                    std::to_string(bytes_.size() - at_) + ")");
    }
  }
  std::string bytes_;
  std::string name_;
  std::size_t at_ = 0;
};

}  // namespace

FaceModel read_sfm_face_model(const fs::path& shape_model, const fs::path& blendshapes) {
  Archive a(read_bytes(shape_model, "Surrey Face Model file"), shape_model.string());
  const auto version = a.read<std::uint32_t>("the MorphableModel version");
  if (version != 1) a.fail(0, "MorphableModel version " + std::to_string(version) + "; furrow reads version 1");
  // Shape PcaModel: mean (3V x 1), orthonormal basis (3V x K), eigenvalues (K x 1), triangles.
  const Eigen::MatrixXf mean = a.matrix("the shape mean");
  if (mean.cols() != 1 || mean.rows() == 0 || mean.rows() % 3 != 0) {
    a.fail(4, "the shape mean is " + std::to_string(mean.rows()) + " x " + std::to_string(mean.cols()) +
                  "; expected 3 #V x 1");
  }
  const Index nv = static_cast<Index>(mean.rows() / 3);
  std::size_t at = a.offset();
  const Eigen::MatrixXf basis = a.matrix("the shape basis");
  if (basis.rows() != mean.rows()) {
    a.fail(at, "the shape basis has " + std::to_string(basis.rows()) + " rows; the mean has " + std::to_string(mean.rows()));
  }
  at = a.offset();
  const Eigen::MatrixXf eigenvalues = a.matrix("the shape eigenvalues");
  if (eigenvalues.size() != basis.cols()) {
    a.fail(at, std::to_string(eigenvalues.size()) + " eigenvalues for " + std::to_string(basis.cols()) + " basis vectors");
  }
  for (Eigen::Index k = 0; k < eigenvalues.size(); ++k) {
    if (!(eigenvalues.data()[k] >= 0)) a.fail(at, "eigenvalue " + std::to_string(k) + " is negative");
  }
  const std::uint64_t triangles = a.count("the triangle count", 1u << 26);
  a.expect_records(triangles, 3 * sizeof(std::int32_t), "the triangles");
  Mesh m;
  m.positions.resize(nv, 3);
  std::copy(mean.data(), mean.data() + mean.size(), m.positions.data());
  m.face_offsets.resize(triangles + 1);
  m.face_vertices.resize(3 * triangles);
  for (std::uint64_t t = 0; t < triangles; ++t) {
    for (int c = 0; c < 3; ++c) m.face_vertices[3 * t + c] = a.read<std::int32_t>("a triangle");
    m.face_offsets[t + 1] = static_cast<Index>(3 * (t + 1));
  }
  // Colour PcaModel: this reader takes shape-only models (eos writes an empty one).
  at = a.offset();
  const Eigen::MatrixXf color_mean = a.matrix("the colour mean");
  a.matrix("the colour basis");
  a.matrix("the colour eigenvalues");
  const std::uint64_t color_triangles = a.count("the colour triangle count", 1u << 26);
  a.expect_records(color_triangles, 3 * sizeof(std::int32_t), "the colour triangles");
  for (std::uint64_t t = 0; t < 3 * color_triangles; ++t) a.read<std::int32_t>("a colour triangle");
  (void)color_mean;
  (void)at;
  // Texture coordinates: #V pairs of doubles, origin top-left (eos flips v when it writes OBJ).
  at = a.offset();
  const std::uint64_t uvs = a.count("the texture coordinate count", 1u << 26);
  if (uvs != 0 && uvs != static_cast<std::uint64_t>(nv)) {
    a.fail(at, std::to_string(uvs) + " texture coordinates for " + std::to_string(nv) + " vertices");
  }
  if (uvs) {
    a.expect_records(uvs, 2 * sizeof(double), "the texture coordinates");
    m.uvs.resize(nv, 2);
    for (Index v = 0; v < nv; ++v) {
      const double u = a.read<double>("a texture coordinate"), w = a.read<double>("a texture coordinate");
      m.uvs(v, 0) = static_cast<float>(u);
      m.uvs(v, 1) = static_cast<float>(1.0 - w);
    }
    m.face_uvs = m.face_vertices;
  }
  if (!a.at_end()) a.fail(a.offset(), std::to_string(a.size() - a.offset()) + " bytes after the model's last field");
  validate(m, shape_model.string());

  std::vector<std::string> identity_names;
  std::vector<MatrixX3fR> identity_deltas;
  for (Eigen::Index k = 0; k < basis.cols(); ++k) {
    MatrixX3fR d(nv, 3);
    const float s = std::sqrt(eigenvalues.data()[k]);
    for (Index i = 0; i < 3 * nv; ++i) d.data()[i] = basis(i, k) * s;
    identity_deltas.push_back(std::move(d));
    identity_names.push_back("shape" + std::to_string(k));
  }
  std::vector<std::string> expression_names;
  std::vector<MatrixX3fR> expression_deltas;
  if (!blendshapes.empty()) {
    Archive b(read_bytes(blendshapes, "Surrey Face Model blendshape file"), blendshapes.string());
    const std::uint64_t n = b.count("the blendshape count", 4096);
    for (std::uint64_t k = 0; k < n; ++k) {
      expression_names.push_back(b.string("a blendshape name"));
      const std::size_t start = b.offset();
      const Eigen::MatrixXf d = b.matrix("a blendshape's offsets");
      if (d.rows() != 3 * nv || d.cols() != 1) {
        b.fail(start, "blendshape '" + expression_names.back() + "' is " + std::to_string(d.rows()) + " x " +
                          std::to_string(d.cols()) + "; the model needs " + std::to_string(3 * nv) + " x 1");
      }
      MatrixX3fR dd(nv, 3);
      std::copy(d.data(), d.data() + d.size(), dd.data());
      expression_deltas.push_back(std::move(dd));
    }
    if (!b.at_end()) b.fail(b.offset(), std::to_string(b.size() - b.offset()) + " bytes after the last blendshape");
  }
  FaceModel model = FaceModel::from_deltas(std::move(m), identity_names, identity_deltas, expression_names,
                                           expression_deltas);
  model.source = "Surrey Face Model " + shape_model.string() + (blendshapes.empty() ? "" : " + " + blendshapes.string()) +
                 " (" + std::to_string(identity_names.size()) + " shape modes, " +
                 std::to_string(expression_names.size()) + " expressions)";
  model.unit = "mm";
  return model;
}

FaceModel read_face_model(const fs::path& path, const IctModelOptions& ict) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("face model " + path.string() + " does not exist");
  const bool is_ict = fs::is_directory(path, ec) && fs::exists(path / kIctNeutral, ec);
  require(is_ict || ict.identity_modes_file.empty(), [&] {
    return "identity modes file " + ict.identity_modes_file.string() + ": only for an ICT-FaceKit model folder; " +
           path.string() + " is not one";
  });
  if (fs::is_directory(path, ec)) {
    if (is_ict) return read_ict_face_model(path, ict);
    std::vector<fs::path> shapes;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("sfm_shape_", 0) == 0 && e.path().extension() == ".bin") shapes.push_back(e.path());
    }
    std::sort(shapes.begin(), shapes.end());
    if (!shapes.empty()) {
      const std::string suffix = shapes[0].filename().string().substr(10);  // "3448.bin"
      const fs::path bs = path / ("expression_blendshapes_" + suffix);
      return read_sfm_face_model(shapes[0], fs::exists(bs, ec) ? bs : fs::path());
    }
    throw InvalidInput(path.string() + " is not a face model folder: expected " + kIctNeutral +
                       " (ICT-FaceKit) or sfm_shape_*.bin (Surrey Face Model)");
  }
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".glb" || ext == ".gltf") return read_gltf_face_model(path);
  if (ext == ".bin") return read_sfm_face_model(path);
  throw InvalidInput(path.string() + " is not a face model: expected an ICT-FaceKit folder, a Surrey Face Model "
                     "(.bin or its folder) or a glTF with morph targets (.glb, .gltf)");
}

WeightAnimation read_weight_animation(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  WeightAnimation a;
  if (ext == ".glb" || ext == ".gltf") {
    const GltfMesh g = read_gltf(path);
    require(!g.animations.empty(), path.string() + ": mesh '" + g.name + "' has no morph weight animation");
    for (const MorphTarget& t : g.targets) a.names.push_back(t.name);
    a.times = g.animations[0].times;
    a.weights = g.animations[0].weights;
    a.source = path.string() + " animation '" + g.animations[0].name + "'";
  } else {
    const std::string text = read_bytes(path, "weight animation");
    const std::string where = path.string();
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInput(where + " is not valid JSON: " + e.what());
    }
    try {
      for (const auto& n : j.at("target_names")) a.names.push_back(n.get<std::string>());
      const auto& w = j.at("weights");
      require(w.is_array() && !w.empty(), where + ": 'weights' must be a non-empty list of frames");
      a.weights.resize(static_cast<Eigen::Index>(w.size()), static_cast<Eigen::Index>(a.names.size()));
      for (std::size_t f = 0; f < w.size(); ++f) {
        require(w[f].is_array() && w[f].size() == a.names.size(), [&] {
          return where + ": frame " + std::to_string(f) + " has " + std::to_string(w[f].is_array() ? w[f].size() : 0) +
                 " weights; 'target_names' has " + std::to_string(a.names.size());
        });
        for (std::size_t t = 0; t < a.names.size(); ++t) {
          const double x = w[f][t].get<double>();
          require(std::isfinite(x),
                  [&] { return where + ": frame " + std::to_string(f) + " weight " + a.names[t] + " is not finite"; });
          a.weights(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(t)) = static_cast<float>(x);
        }
      }
      if (j.contains("times")) {
        for (const auto& t : j.at("times")) a.times.push_back(t.get<float>());
        require(a.times.size() == w.size(), where + ": " + std::to_string(a.times.size()) + " times for " +
                                                std::to_string(w.size()) + " frames");
      } else {
        for (std::size_t f = 0; f < w.size(); ++f) a.times.push_back(static_cast<float>(f));
      }
      const char* track = "grp_transform.rotation";
      if (j.contains("tracks") && j["tracks"].contains(track)) {
        const auto& values = j["tracks"][track].at("values");
        if (values.size() == w.size()) {
          for (const auto& q : values) {
            require(q.size() == 4, where + ": " + track + " values must be x, y, z, w quaternions");
            a.head_rotation.emplace_back(q[0].get<float>(), q[1].get<float>(), q[2].get<float>(), q[3].get<float>());
          }
          a.head_rotation_track = track;
        }
      }
      a.source = where + (j.contains("source") && j["source"].is_string() ? " (" + j["source"].get<std::string>() + ")" : "");
    } catch (const nlohmann::json::exception& e) {
      throw InvalidInput(where + ": expected 'target_names' [names] and 'weights' [frames][names] (" + e.what() + ")");
    }
  }
  require(a.weights.rows() > 0, path.string() + " has no frames");
  return a;
}

}  // namespace furrow
