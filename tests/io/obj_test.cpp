#include <furrow/core/error.h>
#include <furrow/io/obj.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace furrow {
namespace {

void expect_parse_error(const std::string& text, const std::string& fragment) {
  try {
    parse_obj(text, "t.obj");
    FAIL() << "no error; expected '" << fragment << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Obj, KeepsQuadsNgonsAndCornerUvs) {
  const std::string text =
      "# mixed\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0.5 0\nv 3 0 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvt 0.25 0.25\nvt 0.9 0.1\n"
      "usemtl skin\nf 1/1 2/2 3/3 4/4\nusemtl eye\nf 2/5 6/6 5/7 3/3 1/1\nf 2/2 6/6 5/7\n";
  const Mesh m = parse_obj(text);
  EXPECT_EQ(m.vertex_count(), 6);
  EXPECT_EQ(m.face_count(), 3);
  EXPECT_EQ(m.face_size(0), 4);
  EXPECT_EQ(m.face_size(1), 5);
  EXPECT_EQ(m.face_size(2), 3);
  ASSERT_TRUE(m.has_uvs());
  EXPECT_EQ(m.uvs.rows(), 7);
  // Vertex 1 (0-based) has UV 1 in face 0 and UV 4 in face 1: a seam survives.
  EXPECT_EQ(m.face_uvs[1], 1);
  EXPECT_EQ(m.face_uvs[4], 4);
  EXPECT_EQ(m.material_names, (std::vector<std::string>{"skin", "eye"}));
  EXPECT_EQ(m.face_materials, (std::vector<Index>{0, 1, 1}));

  std::ostringstream out;
  write_obj(out, m);
  const Mesh back = parse_obj(out.str());
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.uvs, m.uvs);
  EXPECT_EQ(back.face_offsets, m.face_offsets);
  EXPECT_EQ(back.face_vertices, m.face_vertices);
  EXPECT_EQ(back.face_uvs, m.face_uvs);
  EXPECT_EQ(back.face_materials, m.face_materials);
}

TEST(Obj, AcceptsNormalsNegativeIndicesCrlfAndComments) {
  const Mesh m = parse_obj("v 0 0 0 1\r\nv 1 0 0\r\nv 1 1 0 # trailing comment\r\nvn 0 0 1\r\n"
                           "o thing\r\ng group\r\ns off\r\nf -3//1 -2//1 -1//1\r\n");
  EXPECT_EQ(m.face_vertices, (std::vector<Index>{0, 1, 2}));
  EXPECT_FALSE(m.has_uvs());
}

TEST(Obj, ParsesFloatsExactlyAsFloat32) {
  const Mesh m = parse_obj("v 0.490392625 0.0975451618 -1\nv 1e-3 +2.5 -0\nv 1 1 1\nf 1 2 3\n");
  EXPECT_EQ(m.positions(0, 0), std::strtof("0.490392625", nullptr));
  EXPECT_EQ(m.positions(0, 1), std::strtof("0.0975451618", nullptr));
  EXPECT_EQ(m.positions(1, 1), 2.5f);
}

TEST(Obj, MalformedLinesNameFileAndLine) {
  expect_parse_error("v 0 0 0\nv 1 x 0\n", "t.obj:2: 'x' is not a number");
  expect_parse_error("v 0 0\n", "t.obj:1: a v line needs 3 coordinates");
  expect_parse_error("v 0 0 0 0 0 0 0 0\n", "t.obj:1");
  expect_parse_error("v nan 0 0\n", "non-finite");
  expect_parse_error("v 1e99 0 0\n", "out of float range");
  expect_parse_error("vt a\n", "t.obj:1");
  expect_parse_error("vn 0 0\n", "vn line needs 3");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "at least 3 corners");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "malformed vertex index");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "relative vertex index -4");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "t.obj:4: face 0 uses vertex 4 (1-based); the file has 3");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", "texture coordinate 2");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n", "has no texture coordinate");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/1\n", "has a texture coordinate but earlier corners have none");
  expect_parse_error("v 0 0 0\nbogus\n", "unknown OBJ statement 'bogus'");
  expect_parse_error(std::string("v 0 0 0\n\x01\xff\n"), "unknown OBJ statement");
  expect_parse_error(std::string("v 0 0 0\0\n", 9), "NUL byte");
  expect_parse_error("", "defines no vertices");
  expect_parse_error("v 0 0 0\n", "defines no faces");
  expect_parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", "beyond any mesh");
}

TEST(Obj, MissingFileAndDirectoryAreIoErrors) {
  EXPECT_THROW(read_obj("/nonexistent/x.obj"), IoError);
  test::TempDir tmp;
  EXPECT_THROW(read_obj(tmp.path()), IoError);
}

TEST(Obj, WriteIsAtomicAndRefusesToOverwrite) {
  test::TempDir tmp;
  const Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_obj(tmp / "a.obj", m);
  EXPECT_THROW(write_obj(tmp / "a.obj", m), IoError);
  EXPECT_NO_THROW(write_obj(tmp / "a.obj", m, Overwrite::allow));
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"a.obj"});
  EXPECT_EQ(read_obj(tmp / "a.obj").positions, m.positions);
}

TEST(Obj, IctFaceKitNeutralKeepsItsTopology) {
  const Mesh m = read_obj(test::data_path("ict-facekit/FaceXModel/generic_neutral_mesh.obj"));
  EXPECT_EQ(m.vertex_count(), 26719);
  EXPECT_EQ(m.uvs.rows(), 28911);
  EXPECT_EQ(m.face_count(), 26384);
  Index quads = 0, tris = 0;
  for (Index f = 0; f < m.face_count(); ++f) (m.face_size(f) == 4 ? quads : tris) += 1;
  EXPECT_EQ(quads, 25836);
  EXPECT_EQ(tris, 548);
  EXPECT_FALSE(m.material_names.empty());
}

TEST(Obj, ReferenceMeshCoordinatesAreExactFloat32) {
  // The reference OBJs print Blender's float32 with %.9g: reading must give back exactly those floats.
  const auto path = test::reference_path("mesh-tension/meshes/sphere7k_wave_deformed.obj");
  const Mesh m = read_obj(path);
  std::ifstream in(path);
  std::string line;
  Index v = 0;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream s(line.substr(2));
    std::string x, y, z;
    s >> x >> y >> z;
    ASSERT_EQ(m.positions(v, 0), std::strtof(x.c_str(), nullptr)) << v;
    ASSERT_EQ(m.positions(v, 1), std::strtof(y.c_str(), nullptr)) << v;
    ASSERT_EQ(m.positions(v, 2), std::strtof(z.c_str(), nullptr)) << v;
    ++v;
  }
  EXPECT_EQ(v, m.vertex_count());
}

}  // namespace
}  // namespace furrow
