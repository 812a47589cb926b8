// read_mesh (io/mesh_io.h): the reader chosen by the extension, in any case, and refusals that name
// the file.
#include <furrow/core/error.h>
#include <furrow/io/gltf.h>
#include <furrow/io/mesh_io.h>
#include <furrow/io/obj.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>

#include <fstream>

namespace furrow {
namespace {

TEST(ReadMesh, ChoosesTheReaderByExtension) {
  const auto obj = test::ict_path("generic_neutral_mesh.obj");
  const Mesh a = read_mesh(obj), b = read_obj(obj);
  EXPECT_EQ(a.vertex_count(), b.vertex_count());
  EXPECT_TRUE(a.positions == b.positions);
  EXPECT_EQ(a.material_names, b.material_names);
  const auto glb = test::data_path("facecap/derived/facecap_decoded.glb");
  const Mesh g = read_mesh(glb);
  EXPECT_TRUE(g.positions == read_gltf(glb).mesh.positions);
  // the extension in any case
  test::TempDir tmp;
  const auto upper = tmp / "FACE.OBJ";
  std::filesystem::copy_file(obj, upper);
  EXPECT_EQ(read_mesh(upper).vertex_count(), b.vertex_count());
}

TEST(ReadMesh, RefusesOtherFormatsAndMissingFiles) {
  test::TempDir tmp;
  const auto ply = tmp / "scan.ply";
  std::ofstream(ply) << "ply\n";
  test::expect_invalid([&] { read_mesh(ply); }, "scan.ply: unknown mesh format '.ply'; expected .obj, .gltf or .glb");
  EXPECT_THROW(read_mesh(tmp / "none.obj"), IoError);
  EXPECT_THROW(read_mesh(tmp / "none.stl"), IoError) << "a missing file is an I/O error whatever its extension";
}

}  // namespace
}  // namespace furrow
