// float32 .npy arrays: what write_npy writes reads back; numpy's other layouts and damaged files are
// refused naming the file and what was found.
#include <furrow/core/error.h>
#include <furrow/io/npy.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace furrow {
namespace {
namespace fs = std::filesystem;

// A version-1.0 .npy with `header` (a dict literal) and `data_bytes` bytes of data.
fs::path write_raw(const fs::path& path, const std::string& header, const std::string& data_bytes, char major = 1) {
  std::string bytes = std::string("\x93NUMPY", 6) + major + '\0';
  const std::string h = header + "\n";
  if (major == 1) {
    bytes += static_cast<char>(h.size() & 0xff);
    bytes += static_cast<char>(h.size() >> 8);
  } else {
    for (int i = 0; i < 4; ++i) bytes += static_cast<char>((h.size() >> (8 * i)) & 0xff);
  }
  bytes += h + data_bytes;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

std::string floats(const std::vector<float>& v) {
  std::string s(v.size() * sizeof(float), '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

TEST(Npy, ReadsWhatWriteNpyWrites) {
  test::TempDir tmp;
  const std::vector<float> v = {1.5f, -2.0f, 3.25f, 0.0f, 1e-30f, 7.0f};
  write_npy(tmp / "a.npy", v, 2, 3);
  const NpyArray a = read_npy(tmp / "a.npy");
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.data, v);
}

TEST(Npy, ReadsAnyRankAndVersionsTwoAndThree) {
  test::TempDir tmp;
  const std::vector<float> v = {1, 2, 3, 4, 5, 6, 7, 8};
  const NpyArray a = read_npy(write_raw(tmp / "a.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }", floats(v)));
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 2, 2}));
  EXPECT_EQ(a.data, v);
  const NpyArray b = read_npy(write_raw(tmp / "b.npy", "{\"descr\": \"<f4\", \"fortran_order\": False, \"shape\": (8,)}", floats(v), 2));
  EXPECT_EQ(b.shape, (std::vector<std::size_t>{8}));
  EXPECT_EQ(b.data, v);
  const NpyArray c = read_npy(write_raw(tmp / "c.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", "", 3));
  EXPECT_EQ(c.shape, (std::vector<std::size_t>{0, 3}));
  EXPECT_TRUE(c.data.empty());
}

TEST(Npy, RefusesWhatItCannotReadAsFloat32InCOrder) {
  test::TempDir tmp;
  const std::string ok = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }";
  const std::string four = floats({1, 2, 3, 4});
  std::ofstream(tmp / "text.npy") << "not an array";
  test::expect_invalid([&] { read_npy(tmp / "text.npy"); }, "text.npy: not a .npy file");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "v9.npy", ok, four, 9)); }, "format version 9.0");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "f8.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", four + four)); },
                       "dtype '<f8'; expected '<f4'");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "be.npy", "{'descr': '>f4', 'fortran_order': False, 'shape': (2, 2), }", four)); },
                       "dtype '>f4'");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "fo.npy", "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", four)); },
                       "Fortran order");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "short.npy", ok, four.substr(0, 12))); },
                       "needs 16 bytes of data; the file has 12");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "long.npy", ok, four + "x")); }, "the file has 17");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "neg.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (-2, 2), }", four)); },
                       "dimension '-2'");
  test::expect_invalid([&] { read_npy(write_raw(tmp / "noshape.npy", "{'descr': '<f4', 'fortran_order': False}", four)); },
                       "no 'shape'");
  // a header longer than the file
  std::ofstream(tmp / "cut.npy", std::ios::binary) << std::string("\x93NUMPY\x01\x00\xff\x00{'descr'", 18);
  test::expect_invalid([&] { read_npy(tmp / "cut.npy"); }, "the .npy header says 255 bytes");
  EXPECT_THROW(read_npy(tmp / "missing.npy"), IoError);
}

}  // namespace
}  // namespace furrow
