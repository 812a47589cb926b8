#include <furrow/io/npy.h>

#include <furrow/core/error.h>

#include "detail/read_file.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>

namespace furrow {
namespace {

static_assert(std::endian::native == std::endian::little, "furrow reads and writes '<f4' arrays in place");

// The value of `key` in a .npy header (a Python dict literal), from its first character on; npos if
// the key is absent.
std::size_t value_of(const std::string& header, const std::string& key) {
  for (const char q : {'\'', '"'}) {
    const std::size_t k = header.find(std::string(1, q) + key + q);
    if (k == std::string::npos) continue;
    std::size_t colon = header.find(':', k + key.size() + 2);
    if (colon == std::string::npos) return std::string::npos;
    ++colon;
    while (colon < header.size() && header[colon] == ' ') ++colon;
    return colon;
  }
  return std::string::npos;
}

}  // namespace

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string bytes = detail::read_file(path, "a .npy array");
  const std::string where = path.string();
  require(bytes.size() >= 10 && bytes.compare(0, 6, "\x93NUMPY") == 0,
          [&] { return where + ": not a .npy file (expected the magic \\x93NUMPY)"; });
  const auto major = static_cast<unsigned char>(bytes[6]);
  require(major >= 1 && major <= 3, [&] {
    return where + ": .npy format version " + std::to_string(major) + "." +
           std::to_string(static_cast<unsigned char>(bytes[7])) + "; expected 1.0, 2.0 or 3.0";
  });
  std::size_t header_len = 0, offset = 0;
  const auto byte = [&](std::size_t i) { return static_cast<std::size_t>(static_cast<unsigned char>(bytes[i])); };
  if (major == 1) {
    header_len = byte(8) | byte(9) << 8;
    offset = 10;
  } else {
    require(bytes.size() >= 12, [&] { return where + ": truncated .npy header"; });
    header_len = byte(8) | byte(9) << 8 | byte(10) << 16 | byte(11) << 24;
    offset = 12;
  }
  require(offset + header_len <= bytes.size(), [&] {
    return where + ": the .npy header says " + std::to_string(header_len) + " bytes; the file has " +
           std::to_string(bytes.size() - offset) + " after its preamble";
  });
  const std::string header = bytes.substr(offset, header_len);

  const std::size_t d = value_of(header, "descr");
  require(d != std::string::npos, [&] { return where + ": the .npy header has no 'descr'"; });
  const std::size_t d_end = header.find_first_of("'\"", d + 1);
  const std::string descr = d_end == std::string::npos ? "" : header.substr(d + 1, d_end - d - 1);
  require(descr == "<f4", [&] {
    return where + ": dtype '" + descr + "'; expected '<f4' (little-endian float32: numpy's astype('<f4'))";
  });
  const std::size_t f = value_of(header, "fortran_order");
  require(f != std::string::npos, [&] { return where + ": the .npy header has no 'fortran_order'"; });
  require(header.compare(f, 5, "False") == 0,
          [&] { return where + ": the array is in Fortran order; expected C order (numpy's ascontiguousarray)"; });
  const std::size_t s = value_of(header, "shape");
  require(s != std::string::npos && header[s] == '(', [&] { return where + ": the .npy header has no 'shape' tuple"; });
  const std::size_t s_end = header.find(')', s);
  require(s_end != std::string::npos, [&] { return where + ": the .npy header's 'shape' tuple is not closed"; });

  NpyArray out;
  std::size_t count = 1;
  std::istringstream dims(header.substr(s + 1, s_end - s - 1));
  for (std::string item; std::getline(dims, item, ',');) {
    const std::size_t a = item.find_first_not_of(' ');
    if (a == std::string::npos) continue;  // the trailing comma of a 1-tuple
    const std::size_t b = item.find_last_not_of(' ');
    const std::string digits = item.substr(a, b - a + 1);
    require(!digits.empty() && digits.find_first_not_of("0123456789") == std::string::npos && digits.size() <= 12,
            [&] { return where + ": the .npy shape has a dimension '" + digits + "'; expected a non-negative integer"; });
    out.shape.push_back(std::stoull(digits));
    count *= out.shape.back();
  }
  const std::size_t data_bytes = bytes.size() - offset - header_len;
  require(data_bytes == count * sizeof(float), [&] {
    return where + ": a float32 array of shape (" + header.substr(s + 1, s_end - s - 1) + ") needs " +
           std::to_string(count * sizeof(float)) + " bytes of data; the file has " + std::to_string(data_bytes);
  });
  out.data.resize(count);
  if (count > 0) std::memcpy(out.data.data(), bytes.data() + offset + header_len, data_bytes);
  return out;
}

void write_npy(const std::filesystem::path& path, const std::vector<float>& data, std::size_t rows, std::size_t cols,
               Overwrite overwrite) {
  require(data.size() == rows * cols, "write_npy: " + std::to_string(data.size()) + " values for a " +
                                          std::to_string(rows) + " x " + std::to_string(cols) + " array");
  std::ostringstream header;
  header << "{'descr': '<f4', 'fortran_order': False, 'shape': (" << rows << ", " << cols << "), }";
  std::string h = header.str();
  const std::size_t total = 10 + h.size() + 1;
  h.append((64 - total % 64) % 64, ' ');
  h.push_back('\n');
  write_file_atomically(path, overwrite, [&](std::ostream& o) {
    o.write("\x93NUMPY\x01\x00", 8);
    const auto len = static_cast<std::uint16_t>(h.size());
    const char le[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
    o.write(le, 2);
    o.write(h.data(), static_cast<std::streamsize>(h.size()));
    o.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(float)));
  });
}

}  // namespace furrow
