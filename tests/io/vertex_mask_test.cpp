#include <furrow/core/error.h>
#include <furrow/io/vertex_mask.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(VertexMask, ArrayAndObjectForms) {
  EXPECT_EQ(parse_vertex_mask("[3, 1, 2]"), (std::vector<Index>{3, 1, 2}));
  EXPECT_EQ(parse_vertex_mask(R"({"mesh": "x", "mask_vertex_indices": [0, 5]})"), (std::vector<Index>{0, 5}));
  EXPECT_TRUE(parse_vertex_mask("[]").empty());
}

TEST(VertexMask, ReferenceMaskReads) {
  const auto mask = read_vertex_mask(test::reference_path("mesh-tension/mask_left_half.json"));
  EXPECT_FALSE(mask.empty());
  EXPECT_EQ(mask.front(), 0);
}

TEST(VertexMask, BadInputNamesTheEntry) {
  EXPECT_THROW(parse_vertex_mask("{"), InvalidInput);
  EXPECT_THROW(parse_vertex_mask("42"), InvalidInput);
  EXPECT_THROW(parse_vertex_mask(R"({"indices": []})"), InvalidInput);
  try {
    parse_vertex_mask("[1, 2.5]", "m.json");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("m.json: mask entry 1 is 2.5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_vertex_mask("[\"a\"]"), InvalidInput);
  EXPECT_THROW(parse_vertex_mask("[-3]"), InvalidInput);
  EXPECT_THROW(parse_vertex_mask("[99999999999]"), InvalidInput);
  EXPECT_THROW(read_vertex_mask("/nonexistent/mask.json"), IoError);
  // Found by fuzz/mask_fuzz: a number too large for a double is invalid input, not an escaping
  // nlohmann exception.
  EXPECT_THROW(parse_vertex_mask("9e50000J5]J"), InvalidInput);
  EXPECT_THROW(parse_vertex_mask("[1e400]"), InvalidInput);
}

TEST(VertexMask, ReadsTheListUnderAnotherKey) {
  EXPECT_EQ(parse_vertex_mask(R"({"a": [1], "b": [2, 3]})", "r.json", "b"), (std::vector<Index>{2, 3}));
  EXPECT_EQ(parse_vertex_mask("[4]", "r.json", "b"), (std::vector<Index>{4}));
  try {
    parse_vertex_mask(R"({"a": [1]})", "r.json", "b");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("r.json: a mask object needs the key 'b'"), std::string::npos) << e.what();
  }
  // ICT-FaceKit's vertex lists, e.g. the 7801 vertices of the fitting region.
  const auto fit = read_vertex_mask(test::data_path("ict-facekit/FaceXModel/vertex_indices.json"), "idx_to_fitting_verts");
  EXPECT_EQ(fit.size(), 7801u);
}

}  // namespace
}  // namespace furrow
