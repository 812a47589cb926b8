#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/ply.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

#include <cstring>

namespace furrow {
namespace {

TEST(Ply, BinaryLayoutWithColours) {
  const Mesh m = make_grid(2, 1, 2.0f, 1.0f);  // 6 vertices, 2 quads
  ColorsU8 c(6, 3);
  for (Index v = 0; v < 6; ++v) c.row(v) << std::uint8_t(10 * v), std::uint8_t(255 - v), std::uint8_t(7);
  test::TempDir tmp;
  write_ply(tmp / "g.ply", m, m.positions, c);
  const std::string s = test::read_text(tmp / "g.ply");
  const std::size_t end = s.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::size_t body = end + 11;
  EXPECT_EQ(s.size(), body + 6 * 15 + 2 * (1 + 4 * 4));
  float x;
  std::memcpy(&x, s.data() + body + 15 * 4, 4);
  EXPECT_EQ(x, m.positions(4, 0));
  EXPECT_EQ(static_cast<unsigned char>(s[body + 15 * 4 + 12]), 40);
  EXPECT_EQ(static_cast<unsigned char>(s[body + 6 * 15]), 4) << "quads stay quads";
}

TEST(Ply, SizeMismatchWritesNothing) {
  const Mesh m = make_grid(2, 1, 2.0f, 1.0f);
  test::TempDir tmp;
  EXPECT_THROW(write_ply(tmp / "g.ply", m, m.positions, ColorsU8::Zero(2, 3)), InvalidInput);
  EXPECT_TRUE(tmp.entries().empty());
}

}  // namespace
}  // namespace furrow
