#include <furrow/geometry/primitives.h>
#include <furrow/io/tension_csv.h>

#include "support/csv.h"

#include <gtest/gtest.h>

#include <sstream>

namespace furrow {
namespace {

TEST(TensionCsv, AbsentEntriesAreEmptyAndDoublesRoundTrip) {
  const Mesh m = make_grid(4, 1, 4.0f, 1.0f);
  MatrixX3fR p = m.positions;
  p.col(0) = p.col(0).array() * (1.0f + 0.3f * p.col(0).array());
  TensionOptions o;
  o.vertex_mask = {0, 1, 2, 5, 6, 7};
  o.compress_iterations = -1;
  const TensionResult r = TensionEvaluator(m, o).evaluate(p);
  std::ostringstream out;
  write_tension_csv(out, r);
  const test::CsvTable t = test::parse_csv(out.str());
  ASSERT_EQ(t.rows, static_cast<std::size_t>(m.vertex_count()));
  for (Index v = 0; v < m.vertex_count(); ++v) {
    EXPECT_EQ(*t.column("vertex_index")[v], v);
    EXPECT_EQ(*t.column("t_initial")[v], r.initial(v));
    EXPECT_EQ(t.column("t_stretch")[v].has_value(), bool(r.in_stretch[v]));
    EXPECT_EQ(t.column("t_compress")[v].has_value(), bool(r.in_compress[v]));
    if (r.in_stretch[v]) {
      EXPECT_EQ(*t.column("t_stretch")[v], r.stretch[v]);
    }
    EXPECT_EQ(*t.column("t_merged")[v], r.merged[v]);
    EXPECT_EQ(t.column("w_stretch")[v].has_value(), bool(r.in_mask[v]));
    if (r.in_mask[v]) {
      EXPECT_EQ(static_cast<float>(*t.column("w_compress")[v]), r.w_compress[v]);
    }
  }
}

}  // namespace
}  // namespace furrow
