#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/identity.h>
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>

#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace furrow {
namespace {

struct IdentityDir {
  test::TempDir tmp;
  std::filesystem::path dir = tmp / "id";
  std::filesystem::path mesh = tmp / "grid.obj";
  Identity id;
  IdentityDir() {
    write_obj(mesh, make_grid(8, 8, 1.0f, 1.0f));
    id.name = "grid-fixture";
    id.neutral = read_obj(mesh);
    id.maps = make_fixture_maps(48, 40, 2);
    id.fixture = true;
    write_identity(dir, id, mesh, mesh);
  }
  nlohmann::json manifest() const { return nlohmann::json::parse(test::read_text(dir / "identity.json")); }
  void set_manifest(const nlohmann::json& j) const { test::write_text(dir / "identity.json", j.dump()); }
};

void expect_invalid(const std::filesystem::path& dir, const std::string& fragment) {
  try {
    load_identity(dir);
    FAIL() << "expected '" << fragment << "'";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Identity, WriteThenLoadRoundTrips) {
  IdentityDir d;
  const Identity back = load_identity(d.dir);
  EXPECT_EQ(back.name, "grid-fixture");
  EXPECT_TRUE(back.fixture);
  EXPECT_EQ(back.neutral.vertex_count(), 81);
  EXPECT_EQ(back.maps.albedo_neutral.width, 48);
  EXPECT_EQ(back.maps.albedo_neutral.height, 40);
  EXPECT_EQ(back.maps.albedo_neutral.color_space, ColorSpace::srgb);
  EXPECT_EQ(back.albedo_format, PixelFormat::uint8);
  // 8-bit albedo: within half a code; float EXR displacement: exact.
  for (std::size_t i = 0; i < back.maps.albedo_neutral.pixels.size(); ++i) {
    ASSERT_NEAR(back.maps.albedo_neutral.pixels[i], d.id.maps.albedo_neutral.pixels[i], 0.5f / 255 + 1e-6f);
  }
  EXPECT_EQ(back.maps.displacement_compressed.pixels, d.id.maps.displacement_compressed.pixels);
}

TEST(Identity, MidLevelAndScaleGiveHeights) {
  IdentityDir d;
  auto j = d.manifest();
  j["displacement"]["mid_level"] = 0.5;
  j["displacement"]["scale"] = 2.0;
  d.set_manifest(j);
  const Identity back = load_identity(d.dir);
  EXPECT_FLOAT_EQ(back.maps.displacement_neutral.pixels[0], (d.id.maps.displacement_neutral.pixels[0] - 0.5f) * 2.0f);
}

TEST(Identity, MalformedManifestsAreNamed) {
  {
    IdentityDir d;
    test::write_text(d.dir / "identity.json", "{ nope");
    expect_invalid(d.dir, "not valid JSON");
  }
  {
    IdentityDir d;  // a number beyond double range is a JSON error too
    test::write_text(d.dir / "identity.json", "{\"furrow_identity\": 1e999}");
    expect_invalid(d.dir, "not valid JSON");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    j.erase("neutral_mesh");
    d.set_manifest(j);
    expect_invalid(d.dir, "missing key 'neutral_mesh'");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    j["albedo"]["colour_space"] = "srgb";
    d.set_manifest(j);
    expect_invalid(d.dir, "unknown key 'colour_space'");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    j["albedo"]["color_space"] = "aces";
    d.set_manifest(j);
    expect_invalid(d.dir, "color_space must be");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    j["furrow_identity"] = 7;
    d.set_manifest(j);
    expect_invalid(d.dir, "'furrow_identity' must be 1");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    j["displacement"]["scale"] = 0;
    d.set_manifest(j);
    expect_invalid(d.dir, "'scale' must not be 0");
  }
}

TEST(Identity, MissingOrMismatchedMapsAndMeshesWithoutUvs) {
  {
    IdentityDir d;
    std::filesystem::remove(d.dir / "albedo_expanded.png");
    expect_invalid(d.dir, "'expanded' map");
  }
  {
    IdentityDir d;
    write_image(d.dir / "albedo_compressed.png", make_fixture_maps(32, 40).albedo_compressed, PixelFormat::uint8,
                Overwrite::allow);
    expect_invalid(d.dir, "albedo compressed map is 32 x 40 x 3; albedo neutral is 48 x 40 x 3");
  }
  {
    IdentityDir d;
    write_obj(d.mesh, make_uv_sphere(8, 4), Overwrite::allow);  // no UVs
    expect_invalid(d.dir, "has no texture coordinates");
  }
  {
    IdentityDir d;
    auto j = d.manifest();
    const auto other = d.tmp / "other.obj";
    write_obj(other, make_grid(4, 4, 1, 1));
    j["uv_mesh"] = other.string();
    d.set_manifest(j);
    expect_invalid(d.dir, "uv_mesh");
  }
  expect_invalid("/nonexistent/identity", "does not exist");
}

TEST(Identity, WriteRefusesAnExistingDirectory) {
  IdentityDir d;
  EXPECT_THROW(write_identity(d.dir, d.id, d.mesh, d.mesh), IoError);
  EXPECT_NO_THROW(write_identity(d.dir, d.id, d.mesh, d.mesh, Overwrite::allow));
}

}  // namespace
}  // namespace furrow
