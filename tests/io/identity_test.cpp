#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/identity.h>
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>

#include "support/expect.h"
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
    id.neutral_origin = MapOrigin::fixture;
    id.wrinkle_origin = MapOrigin::generated;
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
  EXPECT_EQ(back.neutral_origin, MapOrigin::fixture);
  EXPECT_EQ(back.wrinkle_origin, MapOrigin::generated);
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

const char* kMinimalManifest =
    R"({"furrow_identity": 1, "neutral_mesh": "n.obj",
        "albedo": {"neutral": "a.png", "compressed": "b.png", "expanded": "c.png"},
        "displacement": {"neutral": "d.exr", "compressed": "e.exr", "expanded": "f.exr"}})";

TEST(IdentityManifest, ParsesFileNamesAsWrittenWithDefaults) {
  const IdentityManifest m = parse_identity_manifest(kMinimalManifest, "m.json");
  EXPECT_EQ(m.name, "");
  EXPECT_EQ(m.neutral_mesh, "n.obj");
  EXPECT_EQ(m.uv_mesh, "");
  EXPECT_TRUE(m.uv_materials.empty());
  EXPECT_EQ(m.neutral_origin, MapOrigin::scanned);
  EXPECT_EQ(m.wrinkle_origin, MapOrigin::scanned);
  EXPECT_EQ(m.albedo_color_space, ColorSpace::srgb);
  EXPECT_EQ(m.albedo_compressed, "b.png");
  EXPECT_EQ(m.displacement_expanded, "f.exr");
  EXPECT_EQ(m.displacement_mid_level, 0.0);
  EXPECT_EQ(m.displacement_scale, 1.0);
}

TEST(IdentityManifest, EveryMalformedManifestIsInvalidInputNamingTheKey) {
  auto with = [](const std::string& pointer, const nlohmann::json& value) {
    auto j = nlohmann::json::parse(kMinimalManifest);
    j[nlohmann::json::json_pointer(pointer)] = value;
    return j.dump();
  };
  auto bad = [](const std::string& text, const std::string& fragment) {
    test::expect_invalid([&] { parse_identity_manifest(text, "m.json"); }, fragment);
  };
  bad("", "m.json: not valid JSON");
  bad("{\"furrow_identity\": 1", "not valid JSON");
  bad("[1, 2]", "must be a JSON object");
  bad("{\"furrow_identity\": 1, \"neutral_mesh\": 1e99999}", "not valid JSON");  // beyond double range
  bad(with("/furrow_identity", 2), "'furrow_identity' must be 1");
  bad(with("/furrow_identity", 1.0), "'furrow_identity' must be 1");
  // Regression: get<int>() wrapped 2^32 + 1 to 1 and accepted it as version 1.
  bad(with("/furrow_identity", 4294967297ull), "'furrow_identity' must be 1");
  bad(with("/furrow_identity", -4294967295ll), "'furrow_identity' must be 1");
  bad(with("/name", ""), "'name' must be a non-empty string");
  bad(with("/neutral_mesh", nullptr), "'neutral_mesh' must be a non-empty string");
  bad(with("/fixture", "yes"), "'fixture' must be true or false");
  bad(with("/origin", "scanned"), "'origin' must be an object");
  bad(with("/origin", nlohmann::json{{"neutral", "photo"}}), "'photo' is not a map origin");
  bad(with("/origin", nlohmann::json{{"wrinkle", "generated"}}), "unknown key 'wrinkle'");
  {
    nlohmann::json both = nlohmann::json::parse(kMinimalManifest);
    both["fixture"] = true;
    both["origin"] = {{"neutral", "fixture"}};
    bad(both.dump(), "not both");
  }
  // The older boolean: true means both are fixtures; "wrinkles" defaults to the neutral's origin.
  EXPECT_EQ(parse_identity_manifest(with("/fixture", true), "m.json").wrinkle_origin, MapOrigin::fixture);
  EXPECT_EQ(parse_identity_manifest(with("/origin", nlohmann::json{{"neutral", "generated"}}), "m.json").wrinkle_origin,
            MapOrigin::generated);
  bad(with("/uv_materials", "M_Face"), "'uv_materials' must be an array");
  bad(with("/uv_materials", nlohmann::json::array({1})), "entries must be strings");
  bad(with("/albedo", 3), "albedo must be an object");
  bad(with("/albedo/color_space", "rec709"), "color_space must be");
  bad(with("/albedo/colour_space", "srgb"), "unknown key 'colour_space'");
  bad(with("/displacement/scale", 0), "'scale' must not be 0");
  bad(with("/displacement/mid_level", "0.5"), "'mid_level' must be a finite number");
  bad(with("/displacement/units", 7), "'units' must be a non-empty string");
  bad(with("/typo", 1), "m.json: unknown key 'typo'");
  auto j = nlohmann::json::parse(kMinimalManifest);
  j["displacement"].erase("expanded");
  bad(j.dump(), "name all four wrinkle maps (albedo and displacement 'compressed' and 'expanded') or none");
  bad(with("/provenance", "built"), "'provenance' must be an object");
}

TEST(Identity, NeutralOnlyIdentityAndProvenanceRoundTrip) {
  test::TempDir tmp;
  const auto mesh = tmp / "grid.obj";
  write_obj(mesh, make_grid(4, 4, 1.0f, 1.0f));
  Identity id;
  id.name = "scan";
  id.neutral = read_obj(mesh);
  id.maps = make_fixture_maps(16, 16, 1);
  id.has_wrinkle_maps = false;
  id.provenance = R"({"made_by":"test","n":3})";
  write_identity(tmp / "id", id, mesh, mesh);
  EXPECT_FALSE(std::filesystem::exists(tmp / "id" / "albedo_compressed.png"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "id" / "displacement_expanded.exr"));
  const Identity back = load_identity(tmp / "id");
  EXPECT_FALSE(back.has_wrinkle_maps);
  EXPECT_EQ(nlohmann::json::parse(back.provenance), nlohmann::json::parse(id.provenance));
  // The missing maps are the neutral's, so synthesis returns the neutral.
  EXPECT_EQ(back.maps.albedo_compressed.pixels, back.maps.albedo_neutral.pixels);
  EXPECT_EQ(back.maps.displacement_expanded.pixels, back.maps.displacement_neutral.pixels);
  id.provenance = "[1]";
  test::expect_invalid([&] { write_identity(tmp / "id2", id, mesh, mesh); }, "provenance must be a JSON object");
  EXPECT_FALSE(std::filesystem::exists(tmp / "id2"));
}

TEST(Identity, TensionSectionRoundTripsWithItsMask) {
  test::TempDir tmp;
  const auto mesh = tmp / "grid.obj";
  write_obj(mesh, make_grid(4, 4, 1.0f, 1.0f));
  Identity id;
  id.name = "built";
  id.neutral = read_obj(mesh);
  id.maps = make_fixture_maps(16, 16, 1);
  id.has_tension = true;
  id.tension.strength = 9.25;
  id.tension.bias = -0.01;
  id.tension.stretch_iterations = -1;
  id.tension.compress_iterations = 2;
  id.tension.threshold = 0.002;
  id.tension.propagation = PropagationMode::morphology;
  id.tension.vertex_mask = {0, 3, 7};
  id.tension_calibration = R"({"rule":"test","calibrated_strength":9.25})";
  write_identity(tmp / "id", id, mesh, mesh);
  EXPECT_TRUE(std::filesystem::exists(tmp / "id" / "tension_mask.json"));
  const Identity back = load_identity(tmp / "id");
  EXPECT_TRUE(back.has_tension);
  EXPECT_EQ(back.tension, id.tension);
  EXPECT_EQ(nlohmann::json::parse(back.tension_calibration)["calibrated_strength"], 9.25);
  // without a section: the add-on's defaults, and nothing is written
  id.has_tension = false;
  write_identity(tmp / "plain", id, mesh, mesh);
  EXPECT_FALSE(nlohmann::json::parse(test::read_text(tmp / "plain" / "identity.json")).contains("tension"));
  const Identity plain = load_identity(tmp / "plain");
  EXPECT_FALSE(plain.has_tension);
  EXPECT_EQ(plain.tension, TensionOptions{});
  // the record of a frame's settings
  TensionOverrides strength_one;
  strength_one.strength = 1.0;
  const nlohmann::json rec =
      nlohmann::json::parse(tension_record_json(&back.tension, apply_overrides(back.tension, strength_one), {"strength"}));
  EXPECT_EQ(rec["source"], "identity");
  EXPECT_EQ(rec["settings"]["strength"], 1.0);
  EXPECT_EQ(rec["identity_settings"]["strength"], 9.25);
  EXPECT_EQ(rec["settings"]["propagation"], "morphology");
  EXPECT_EQ(rec["settings"]["vertex_mask_size"], 3);
  EXPECT_EQ(rec["overridden"], nlohmann::json::array({"strength"}));
  const nlohmann::json none = nlohmann::json::parse(tension_record_json(nullptr, TensionOptions{}, {}));
  EXPECT_EQ(none["source"], "add-on defaults");
  EXPECT_FALSE(none.contains("identity_settings"));
}

TEST(Identity, MalformedTensionSectionsAreNamed) {
  IdentityDir d;
  auto with = [&](const nlohmann::json& tension) {
    auto j = d.manifest();
    j["tension"] = tension;
    d.set_manifest(j);
  };
  with(3);
  expect_invalid(d.dir, "tension must be an object");
  with({{"strenght", 2}});
  expect_invalid(d.dir, "tension: unknown key 'strenght'");
  with({{"strength", "high"}});
  expect_invalid(d.dir, "'strength' must be a finite number");
  with({{"compress_iterations", 1.5}});
  expect_invalid(d.dir, "'compress_iterations' must be an integer from -1000 to 1000; found 1.5");
  with({{"stretch_iterations", 5000}});
  expect_invalid(d.dir, "'stretch_iterations' must be an integer");
  with({{"threshold", -1}});
  expect_invalid(d.dir, "'threshold' must be >= 0");
  with({{"propagation", "textbook"}});
  expect_invalid(d.dir, "propagation 'textbook'");
  with({{"calibration", "auto"}});
  expect_invalid(d.dir, "'calibration' must be an object");
  with({{"vertex_mask", "missing.json"}});
  expect_invalid(d.dir, "vertex mask");
  test::write_text(d.dir / "mask.json", "[0, 81]");
  with({{"vertex_mask", "mask.json"}});
  expect_invalid(d.dir, "entry 1 is vertex 81; the neutral mesh has 81 vertices");
  // keys default to the add-on's
  with({{"strength", 4}});
  const Identity id = load_identity(d.dir);
  EXPECT_TRUE(id.has_tension);
  EXPECT_EQ(id.tension.strength, 4.0);
  EXPECT_EQ(id.tension.threshold, 1e-3);
  EXPECT_EQ(id.tension.propagation, PropagationMode::addon);
}

TEST(Identity, WriteRefusesPathsJsonCannotHoldAndWritesNothing) {
  test::TempDir tmp;
  const auto mesh = tmp / "gr\xff.obj";  // a legal Linux file name that is not UTF-8
  write_obj(mesh, make_grid(2, 2, 1.0f, 1.0f));
  Identity id;
  id.name = "x";
  id.neutral = read_obj(mesh);
  id.maps = make_fixture_maps(16, 16, 1);
  test::expect_invalid([&] { write_identity(tmp / "id", id, mesh, mesh); }, "is not valid UTF-8");
  EXPECT_FALSE(std::filesystem::exists(tmp / "id"));
}

TEST(Identity, ManifestThatIsADirectoryIsAnIoError) {
  IdentityDir d;
  std::filesystem::remove(d.dir / "identity.json");
  std::filesystem::create_directory(d.dir / "identity.json");
  test::expect_io_error([&] { load_identity(d.dir); }, "is a directory");
}

TEST(Identity, WriteRefusesAnExistingDirectory) {
  IdentityDir d;
  EXPECT_THROW(write_identity(d.dir, d.id, d.mesh, d.mesh), IoError);
  EXPECT_NO_THROW(write_identity(d.dir, d.id, d.mesh, d.mesh, Overwrite::allow));
}

}  // namespace
}  // namespace furrow
