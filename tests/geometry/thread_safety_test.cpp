// One evaluator shared by several threads (the documented use: built once per topology, evaluated
// per frame from any thread). Each thread evaluates its own frames into its own results, and the
// results equal a single thread's. The sanitizer passes run this file too; the ThreadSanitizer build
// (FURROW_TSAN, scripts/test.sh's third pass) runs only it: there TBB's own parallelism is limited to
// the calling thread, since TBB's library is not instrumented and ThreadSanitizer cannot see its
// hand-offs, so what is checked is the evaluators' shared state under concurrent callers.
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/geometry/tension.h>

#include "support/mesh_builders.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <memory>
#include <thread>
#include <vector>

namespace furrow {
namespace {

#ifdef FURROW_TSAN
constexpr bool kTsan = true;
#else
constexpr bool kTsan = false;
#endif

// TBB runs parallel loops in the calling thread only under ThreadSanitizer (above).
std::unique_ptr<tbb::global_control> serial_tbb_under_tsan() {
  if (!kTsan) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, 1);
}

// Frame k: the rest positions scaled radially by a wave whose phase depends on k.
MatrixX3fR frame(const MatrixX3fR& p, int k) { return test::radial_wave(p, 0.1, 3.0, 0.7 * k); }

constexpr int kThreads = 4;
constexpr int kFramesPerThread = 6;

TEST(ThreadSafety, TensionEvaluatorSharedByThreads) {
  const auto serial = serial_tbb_under_tsan();
  const Mesh m = make_uv_sphere(48, 24);
  TensionOptions o;
  o.stretch_iterations = 2;
  o.compress_iterations = 1;
  const TensionEvaluator ev(m, o);
  std::vector<MatrixX3fR> frames;
  std::vector<TensionResult> expected;
  for (int k = 0; k < kFramesPerThread; ++k) {
    frames.push_back(frame(m.positions, k));
    expected.push_back(ev.evaluate(frames.back()));
  }
  std::vector<std::vector<TensionResult>> got(kThreads, std::vector<TensionResult>(kFramesPerThread));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      // Each thread walks the frames from its own start, reusing its results' buffers twice.
      for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i < kFramesPerThread; ++i) {
          const int k = (i + t) % kFramesPerThread;
          ev.evaluate(frames[k], got[t][k]);
        }
    });
  for (auto& t : threads) t.join();
  for (int t = 0; t < kThreads; ++t)
    for (int k = 0; k < kFramesPerThread; ++k) {
      EXPECT_EQ(got[t][k].merged, expected[k].merged) << "thread " << t << ", frame " << k;
      EXPECT_EQ(got[t][k].w_compress, expected[k].w_compress) << "thread " << t << ", frame " << k;
      EXPECT_EQ(got[t][k].w_stretch, expected[k].w_stretch) << "thread " << t << ", frame " << k;
    }
  EXPECT_GT(expected[0].w_compress.maxCoeff(), 0.0f) << "the frames compress the sphere somewhere";
}

TEST(ThreadSafety, SubdividerSharedByThreads) {
  const auto serial = serial_tbb_under_tsan();
  const Mesh sphere = make_uv_sphere(24, 12);
  SubdivisionOptions o;
  o.level = 2;
  const Subdivider sub(sphere, o);
  std::vector<MatrixX3fR> frames;
  std::vector<SubdividedMesh> expected;
  for (int k = 0; k < kFramesPerThread; ++k) {
    frames.push_back(frame(sphere.positions, k));
    expected.push_back(sub.evaluate(frames.back()));
  }
  std::vector<std::vector<SubdividedMesh>> got(kThreads, std::vector<SubdividedMesh>(kFramesPerThread));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < kFramesPerThread; ++i) {
        const int k = (i + t) % kFramesPerThread;
        sub.evaluate(frames[k], got[t][k]);
      }
    });
  for (auto& t : threads) t.join();
  for (int t = 0; t < kThreads; ++t)
    for (int k = 0; k < kFramesPerThread; ++k) {
      EXPECT_EQ(got[t][k].mesh.positions, expected[k].mesh.positions) << "thread " << t << ", frame " << k;
      EXPECT_EQ(got[t][k].normals, expected[k].normals) << "thread " << t << ", frame " << k;
    }
}

}  // namespace
}  // namespace furrow
