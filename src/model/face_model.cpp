#include <furrow/model/face_model.h>

#include <furrow/core/detail/multiversion.h>
#include <furrow/core/error.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace furrow {
namespace {

// Coordinates per evaluation block: the block's double accumulators (16 KiB) stay in L1.
constexpr Index kBlock = 2048;

std::string name_list(const std::vector<std::string>& names) {
  std::ostringstream s;
  for (std::size_t i = 0; i < names.size() && i < 8; ++i) s << (i ? ", " : "") << names[i];
  if (names.size() > 8) s << ", ... " << names.back();
  return s.str();
}

// acc[i] += c0 * d0[i] in float: the sum of the deltas is small next to the coordinates, so float32
// loses nothing that matters there. The file is built with -ffp-contract=off, so every ISA variant
// rounds alike and gives the same bytes.
FURROW_MULTIVERSION
void accumulate1(float* acc, const float* d0, float c0, Index n) {
  for (Index i = 0; i < n; ++i) acc[i] += c0 * d0[i];
}

// out = mean + sum of deltas, added in double and rounded once: with one shape at weight 1 the sum
// is that shape's delta exactly, so the result is the shape's coordinate (with its residual).
FURROW_MULTIVERSION
void add_mean(float* out, const float* mean, const float* acc, Index n) {
  for (Index i = 0; i < n; ++i) out[i] = static_cast<float>(static_cast<double>(mean[i]) + static_cast<double>(acc[i]));
}

// The non-zero coefficients of one kind, as (column, value).
struct Active {
  std::vector<Index> col;
  std::vector<float> value;
};

Active active_of(CoefficientsRef c) {
  Active a;
  for (Index k = 0; k < static_cast<Index>(c.size()); ++k) {
    if (c[k] != 0.0f) {
      a.col.push_back(k);
      a.value.push_back(c[k]);
    }
  }
  return a;
}

}  // namespace

void FaceModel::check_names(const std::vector<std::string>& names, const char* kind) {
  std::set<std::string> seen;
  for (const std::string& n : names) {
    require(!n.empty(), std::string("a ") + kind + " shape has an empty name");
    require(seen.insert(n).second, std::string(kind) + " shape name '" + n + "' appears twice");
  }
}

FaceModel FaceModel::from_shapes(Mesh mean, const std::vector<std::string>& identity_names,
                                 const std::vector<MatrixX3fR>& identity_shapes,
                                 const std::vector<std::string>& expression_names,
                                 const std::vector<MatrixX3fR>& expression_shapes) {
  validate(mean, "mean mesh");
  require(identity_names.size() == identity_shapes.size(),
          std::to_string(identity_names.size()) + " identity names for " + std::to_string(identity_shapes.size()) +
              " identity shapes");
  require(expression_names.size() == expression_shapes.size(),
          std::to_string(expression_names.size()) + " expression names for " +
              std::to_string(expression_shapes.size()) + " expression shapes");
  FaceModel m;
  m.mean_ = std::move(mean);
  const Index rows = 3 * m.mean_.vertex_count();
  const float* n = m.mean_.positions.data();
  auto build = [&](const std::vector<std::string>& names, const std::vector<MatrixX3fR>& shapes, const char* kind,
                   ShapeDeltas& deltas, Residuals& res) {
    deltas.resize(rows, static_cast<Eigen::Index>(shapes.size()));
    for (std::size_t k = 0; k < shapes.size(); ++k) {
      validate_positions(shapes[k], m.mean_.vertex_count(), std::string(kind) + " shape " + names[k]);
      const float* e = shapes[k].data();
      float* d = deltas.col(static_cast<Eigen::Index>(k)).data();
      for (Index i = 0; i < rows; ++i) {
        d[i] = e[i] - n[i];
        // The double sum the kernel forms for weight 1: mean + delta. Where float32 rounded the
        // delta, keep the rest so that sum + residual is the shape's coordinate again.
        const double sum = static_cast<double>(n[i]) + static_cast<double>(d[i]);
        if (sum != static_cast<double>(e[i])) {
          res.row.push_back(i);
          res.col.push_back(static_cast<Index>(k));
          res.value.push_back(static_cast<float>(static_cast<double>(e[i]) - sum));
        }
      }
    }
  };
  build(identity_names, identity_shapes, "identity", m.identity_, m.identity_residuals_);
  build(expression_names, expression_shapes, "expression", m.expression_, m.expression_residuals_);
  m.finish(identity_names, expression_names);
  return m;
}

FaceModel FaceModel::from_deltas(Mesh mean, const std::vector<std::string>& identity_names,
                                 const std::vector<MatrixX3fR>& identity_deltas,
                                 const std::vector<std::string>& expression_names,
                                 const std::vector<MatrixX3fR>& expression_deltas) {
  validate(mean, "mean mesh");
  require(identity_names.size() == identity_deltas.size(),
          std::to_string(identity_names.size()) + " identity names for " + std::to_string(identity_deltas.size()) +
              " identity modes");
  require(expression_names.size() == expression_deltas.size(),
          std::to_string(expression_names.size()) + " expression names for " +
              std::to_string(expression_deltas.size()) + " expression shapes");
  FaceModel m;
  m.mean_ = std::move(mean);
  const Index rows = 3 * m.mean_.vertex_count();
  auto build = [&](const std::vector<std::string>& names, const std::vector<MatrixX3fR>& in, const char* kind,
                   ShapeDeltas& deltas) {
    deltas.resize(rows, static_cast<Eigen::Index>(in.size()));
    for (std::size_t k = 0; k < in.size(); ++k) {
      validate_positions(in[k], m.mean_.vertex_count(), std::string(kind) + " deltas " + names[k]);
      std::copy(in[k].data(), in[k].data() + rows, deltas.col(static_cast<Eigen::Index>(k)).data());
    }
  };
  build(identity_names, identity_deltas, "identity", m.identity_);
  build(expression_names, expression_deltas, "expression", m.expression_);
  m.finish(identity_names, expression_names);
  return m;
}

void FaceModel::finish(const std::vector<std::string>& identity_names,
                       const std::vector<std::string>& expression_names) {
  check_names(identity_names, "identity");
  check_names(expression_names, "expression");
  identity_names_ = identity_names;
  expression_names_ = expression_names;
  const Index rows = 3 * mean_.vertex_count();
  const Index blocks = (rows + kBlock - 1) / kBlock;
  for (Residuals* r : {&identity_residuals_, &expression_residuals_}) {
    // Entries were appended shape by shape; sort by coordinate so each block reads a contiguous run.
    std::vector<std::size_t> order(r->row.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r->row[a] < r->row[b]; });
    Residuals s;
    for (std::size_t i : order) {
      s.row.push_back(r->row[i]);
      s.col.push_back(r->col[i]);
      s.value.push_back(r->value[i]);
    }
    s.block_offsets.assign(static_cast<std::size_t>(blocks) + 1, 0);
    std::size_t e = 0;
    for (Index b = 0; b <= blocks; ++b) {
      while (e < s.row.size() && s.row[e] < b * kBlock) ++e;
      s.block_offsets[b] = static_cast<Index>(e);
    }
    *r = std::move(s);
  }
  identity_runs_ = find_runs(identity_);
  expression_runs_ = find_runs(expression_);
}

FaceModel::Runs FaceModel::find_runs(const ShapeDeltas& deltas) {
  constexpr Index kChunk = 16;
  const Index rows = static_cast<Index>(deltas.rows()), cols = static_cast<Index>(deltas.cols());
  const Index blocks = (rows + kBlock - 1) / kBlock;
  Runs r;
  r.run_offsets.reserve(static_cast<std::size_t>(blocks) * cols + 1);
  r.run_offsets.push_back(0);
  for (Index b = 0; b < blocks; ++b) {
    const Index begin = b * kBlock, n = std::min(kBlock, rows - begin);
    for (Index k = 0; k < cols; ++k) {
      const float* d = deltas.col(k).data() + begin;
      Index open = -1;
      for (Index c = 0; c < n; c += kChunk) {
        const Index e = std::min(n, c + kChunk);
        bool any = false;
        for (Index i = c; i < e; ++i) any |= d[i] != 0.0f;
        if (any && open < 0) open = c;
        if (!any && open >= 0) {
          r.run_begin.push_back(open);
          r.run_length.push_back(c - open);
          open = -1;
        }
      }
      if (open >= 0) {
        r.run_begin.push_back(open);
        r.run_length.push_back(n - open);
      }
      r.run_offsets.push_back(static_cast<Index>(r.run_begin.size()));
    }
  }
  return r;
}

Index FaceModel::find_expression(const std::string& name) const {
  for (Index k = 0; k < expression_count(); ++k) {
    if (expression_names_[k] == name) return k;
  }
  throw InvalidInput("the model has no expression shape '" + name + "'; it has " + std::to_string(expression_count()) +
                     (expression_count() ? ": " + name_list(expression_names_) : std::string()));
}

void FaceModel::check_coefficients(CoefficientsRef c, Index expected, const char* what,
                                   const std::vector<std::string>& names) const {
  if (c.size() != expected) {
    std::string list = names.empty() ? "" : " (" + name_list(names) + ")";
    throw InvalidInput("got " + std::to_string(c.size()) + " " + what + " coefficients; the model has " +
                       std::to_string(expected) + " " + what + (std::string(what) == "identity" ? " modes" : " shapes") +
                       list);
  }
  for (Index k = 0; k < expected; ++k) {
    require(std::isfinite(c[k]), [&] {
      return std::string(what) + " coefficient " + std::to_string(k) + " (" + names[k] + ") is not finite";
    });
  }
}

// Adds the active columns' non-zero runs of block b, column after column (the same order for every
// element as a dense sum; skipped entries are exact zeros, which add nothing).
namespace {
void accumulate_runs(float* acc, const ShapeDeltas& deltas, const std::vector<Index>& run_offsets,
                     const std::vector<Index>& run_begin, const std::vector<Index>& run_length, const Active& active,
                     Index block, Index begin) {
  const Index cols = static_cast<Index>(deltas.cols());
  for (std::size_t j = 0; j < active.col.size(); ++j) {
    const Index k = active.col[j];
    const float c = active.value[j];
    const float* d = deltas.col(k).data() + begin;
    const Index o = block * cols + k;
    for (Index r = run_offsets[o]; r < run_offsets[o + 1]; ++r) {
      const Index s = run_begin[r];
      accumulate1(acc + s, d + s, c, run_length[r]);
    }
  }
}
}  // namespace

MatrixX3fR FaceModel::evaluate(CoefficientsRef identity, CoefficientsRef expression) const {
  MatrixX3fR out;
  evaluate(identity, expression, out);
  return out;
}

MatrixX3fR FaceModel::apply_to(PositionsRef neutral, CoefficientsRef identity, CoefficientsRef expression) const {
  require(neutral.rows() == vertex_count(), "the neutral has " + std::to_string(neutral.rows()) +
                                                " vertices; the face model has " + std::to_string(vertex_count()));
  MatrixX3fR out;
  evaluate(identity, expression, out);
  out -= mean_.positions;
  out += neutral;
  return out;
}

void FaceModel::evaluate(CoefficientsRef identity, CoefficientsRef expression, MatrixX3fR& out) const {
  require(vertex_count() > 0, "the face model is empty (no mean mesh)");
  check_coefficients(identity, identity_count(), "identity", identity_names_);
  check_coefficients(expression, expression_count(), "expression", expression_names_);
  const Active ai = active_of(identity), ae = active_of(expression);
  const Index rows = 3 * vertex_count();
  if (out.rows() != vertex_count()) out.resize(vertex_count(), 3);
  float* dst = out.data();
  const float* mean = mean_.positions.data();
  const Index blocks = (rows + kBlock - 1) / kBlock;
  auto run = [&](Index b0, Index b1) {
    alignas(64) float acc[kBlock];
    for (Index b = b0; b < b1; ++b) {
      const Index begin = b * kBlock, n = std::min(kBlock, rows - begin);
      std::fill_n(acc, n, 0.0f);
      accumulate_runs(acc, identity_, identity_runs_.run_offsets, identity_runs_.run_begin, identity_runs_.run_length, ai,
                      b, begin);
      accumulate_runs(acc, expression_, expression_runs_.run_offsets, expression_runs_.run_begin,
                      expression_runs_.run_length, ae, b, begin);
      add_mean(dst + begin, mean + begin, acc, n);
      // Coordinates with residuals: mean + sum + residuals of both kinds in double, rounded once.
      const Residuals &ri = identity_residuals_, &re = expression_residuals_;
      Index ei = ri.block_offsets[b], ee = re.block_offsets[b];
      const Index ei1 = ri.block_offsets[b + 1], ee1 = re.block_offsets[b + 1];
      while (ei < ei1 || ee < ee1) {
        const Index row = ei < ei1 && (ee >= ee1 || ri.row[ei] <= re.row[ee]) ? ri.row[ei] : re.row[ee];
        double extra = 0.0;
        for (; ei < ei1 && ri.row[ei] == row; ++ei) extra += double(identity[ri.col[ei]]) * double(ri.value[ei]);
        for (; ee < ee1 && re.row[ee] == row; ++ee) extra += double(expression[re.col[ee]]) * double(re.value[ee]);
        if (extra != 0.0) dst[row] = static_cast<float>(double(mean[row]) + double(acc[row - begin]) + extra);
      }
    }
  };
  // Small work (few coefficients, small meshes) runs on the calling thread: a task costs microseconds.
  const double work = static_cast<double>(rows) * static_cast<double>(ai.col.size() + ae.col.size() + 1);
  if (work < 2e5) {
    run(0, blocks);
  } else {
    tbb::parallel_for(tbb::blocked_range<Index>(0, blocks, 1),
                      [&](const tbb::blocked_range<Index>& r) { run(r.begin(), r.end()); });
  }
}

Mesh FaceModel::evaluate_mesh(CoefficientsRef identity, CoefficientsRef expression) const {
  Mesh m = mean_;
  evaluate(identity, expression, m.positions);
  return m;
}

}  // namespace furrow
