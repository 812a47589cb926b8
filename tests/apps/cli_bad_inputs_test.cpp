// The bad-input corpus (tests/bad_inputs/cases.json, docs/robustness.md#bad-input-corpus): every case
// builds its inputs in a fresh folder, runs the CLI (optionally under a file size limit or without
// root's permission override), and checks the exit code, the one `error: ...` line and its message
// fragment, and that the folder is exactly as it was before the run: nothing written, nothing left
// behind, nothing overwritten.
#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>

#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kCorpus = FURROW_BAD_INPUTS_DIR;

struct Case {
  std::string name;
  json spec;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::vector<Case> load_cases() {
  std::vector<Case> cases;
  std::ifstream in(kCorpus / "cases.json");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    return {{"CasesJsonIsBroken", json{{"broken", e.what()}}}};
  }
  for (const auto& c : j.at("cases")) cases.push_back({c.at("name").get<std::string>(), c});
  return cases;
}

// "\xHH" in names and arguments stands for the byte HH (JSON strings cannot hold invalid UTF-8).
std::string decode_bytes(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 3 < s.size() + 0 && s[i + 1] == 'x' && std::isxdigit(static_cast<unsigned char>(s[i + 2])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 3]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 2, 2), nullptr, 16));
      i += 3;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string expand(const std::string& s, const fs::path& dir) {
  std::string out = decode_bytes(s);
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{dir}", dir.string()},
                                   {"{corpus}", kCorpus.string()},
                                   {"{data}", test::shared_dir().string() + "/data"}}) {
    for (std::size_t p = out.find(key); p != std::string::npos; p = out.find(key, p + value.size())) {
      out.replace(p, key.size(), value);
    }
  }
  return out;
}

void truncate_file(const fs::path& p, const json& op) {
  const auto size = static_cast<long long>(fs::file_size(p));
  long long keep = size;
  if (op.contains("truncate")) keep = op["truncate"].get<long long>();
  if (op.contains("drop_tail")) keep = size - op["drop_tail"].get<long long>();
  if (op.contains("keep_fraction")) keep = static_cast<long long>(size * op["keep_fraction"].get<double>());
  ASSERT_GE(keep, 0) << p;
  ASSERT_LE(keep, size) << p;
  fs::resize_file(p, static_cast<std::uintmax_t>(keep));
}

PixelFormat format_of(const json& op) {
  return parse_pixel_format(op.value("format", std::string("uint8")));
}

// One setup step; see tests/bad_inputs/README.md for the vocabulary.
void apply(const json& op, const fs::path& dir) {
  auto target = [&](const char* k) { return dir / expand(op.at(k).get<std::string>(), dir); };
  if (op.contains("text")) {
    const fs::path p = target("text");
    fs::create_directories(p.parent_path());
    std::string content;
    if (op.at("content").is_array()) {
      for (const auto& line : op["content"]) content += line.get<std::string>() + "\n";
    } else {
      content = op["content"].get<std::string>();
    }
    test::write_text(p, decode_bytes(content));
  } else if (op.contains("copy")) {
    const fs::path from = expand(op["copy"].get<std::string>(), dir);
    const fs::path p = target("to");
    fs::create_directories(p.parent_path());
    if (fs::weakly_canonical(from) != fs::weakly_canonical(p)) {  // same path: cut it in place
      fs::copy_file(from, p, fs::copy_options::overwrite_existing);
      fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
    }
    truncate_file(p, op);
  } else if (op.contains("grid")) {  // an OBJ grid with UVs, n x n quads
    const fs::path p = target("grid");
    fs::create_directories(p.parent_path());
    const Index n = op.value("n", 4);
    Mesh m = make_grid(n, n, 1.0f, 1.0f);
    if (op.value("no_uvs", false)) {
      m.uvs.resize(0, 2);
      m.face_uvs.clear();
    }
    if (op.contains("scale")) m.positions *= op["scale"].get<float>();
    if (op.contains("material")) {  // every face in one material (ICT-FaceKit's M_Face)
      m.material_names = {op["material"].get<std::string>()};
      m.face_materials.assign(static_cast<std::size_t>(m.face_count()), 0);
    }
    write_obj(p, m, Overwrite::allow);
  } else if (op.contains("image")) {  // a generated image, then cut if asked
    const fs::path p = target("image");
    fs::create_directories(p.parent_path());
    const Index w = op.value("width", 16), h = op.value("height", 16), c = op.value("channels", 3);
    ImageF img(h, w, c, ColorSpace::data);
    for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float((i * 37) % 101) / 100.0f;
    if (op.contains("fill")) {  // a number, or "nan" (JSON has no NaN)
      const float v = op["fill"].is_string() ? std::stof(op["fill"].get<std::string>()) : op["fill"].get<float>();
      std::fill(img.pixels.begin(), img.pixels.end(), v);
    }
    write_image(p, img, format_of(op), Overwrite::allow);
    truncate_file(p, op);
  } else if (op.contains("identity")) {  // a fixture identity on a grid mesh (written by the library)
    const fs::path p = target("identity");
    const fs::path mesh = dir / expand(op.value("mesh", std::string("grid.obj")), dir);
    Identity id;
    id.name = p.filename().string();
    id.neutral = read_obj(mesh);
    id.neutral_origin = id.wrinkle_origin = MapOrigin::fixture;
    const Index size = op.value("size", 16);
    id.maps = make_fixture_maps(size, size, 1);
    write_identity(p, id, mesh, mesh, Overwrite::allow);
  } else if (op.contains("json_set")) {  // edit a JSON file: {"json_set": file, "pointer": ..., "value": ...}
    const fs::path p = target("json_set");
    json j = json::parse(test::read_text(p));
    if (op.contains("value")) {
      const json& v = op["value"];
      j[json::json_pointer(op["pointer"].get<std::string>())] = v.is_string() ? json(expand(v.get<std::string>(), dir)) : v;
    } else {
      j.erase(op["pointer"].get<std::string>().substr(1));
    }
    test::write_text(p, j.dump(2));
  } else if (op.contains("mkdir")) {
    fs::create_directories(target("mkdir"));
  } else if (op.contains("chmod")) {
    fs::permissions(target("chmod"), static_cast<fs::perms>(std::stoi(op.at("mode").get<std::string>(), nullptr, 8)));
  } else if (op.contains("symlink")) {
    fs::create_symlink(expand(op.at("to").get<std::string>(), dir), target("symlink"));
  } else {
    FAIL() << "unknown setup step " << op.dump();
  }
}

// What a folder holds, recursively: path -> type, mode, size and content (files), link target.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> s;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path& p = it->path();
    const std::string rel = p.lexically_relative(dir).string();
    struct stat st {};
    ::lstat(p.c_str(), &st);
    std::ostringstream d;
    d << "mode " << std::oct << (st.st_mode & 07777) << std::dec;
    if (it->is_symlink()) {
      d << " link " << fs::read_symlink(p).string();
      it.disable_recursion_pending();
    } else if (it->is_regular_file()) {
      d << " file " << st.st_size << " mtime " << st.st_mtim.tv_sec << "." << st.st_mtim.tv_nsec << " "
        << std::hash<std::string>{}(test::read_text(p));
    } else if (it->is_directory()) {
      d << " dir";
    }
    s[rel] = d.str();
  }
  return s;
}

std::string describe_difference(const std::map<std::string, std::string>& before,
                                 const std::map<std::string, std::string>& after) {
  std::string d;
  for (const auto& [k, v] : after) {
    const auto it = before.find(k);
    if (it == before.end()) d += "  new: " + k + "\n";
    else if (it->second != v) d += "  changed: " + k + " (" + it->second + " -> " + v + ")\n";
  }
  for (const auto& [k, v] : before) {
    if (!after.count(k)) d += "  removed: " + k + "\n";
  }
  return d;
}

class BadInputCorpus : public ::testing::TestWithParam<Case> {};

TEST_P(BadInputCorpus, ExitCodeMessageAndNothingWritten) {
  const json& c = GetParam().spec;
  ASSERT_FALSE(c.contains("broken")) << "tests/bad_inputs/cases.json: " << c["broken"];
  if (c.contains("needs_data")) {
    const fs::path needed = test::shared_dir() / "data" / c["needs_data"].get<std::string>();
    if (!fs::exists(needed)) GTEST_SKIP() << "needs " << needed;
  }
  test::TempDir tmp;
  const fs::path dir = tmp.path();
  for (const auto& op : c.value("setup", json::array())) {
    apply(op, dir);
    if (HasFatalFailure()) return;
  }
  std::vector<std::string> args;
  for (const auto& a : c.at("args")) args.push_back(expand(a.get<std::string>(), dir));

  test::RunLimits limits;
  limits.file_size_limit = c.value("file_size_limit", 0ull);
  limits.drop_dac_override = c.value("read_only", false);
  if (limits.drop_dac_override) {
    // The case is meaningful only if the folder really refuses writes to this (child) process.
    ASSERT_TRUE(c.contains("read_only_folder")) << "a read_only case names its read_only_folder";
    const fs::path folder = dir / expand(c["read_only_folder"].get<std::string>(), dir);
    ASSERT_EQ(fs::status(folder).permissions() & fs::perms::owner_write, fs::perms::none) << folder;
  }
  const auto before = snapshot(dir);
  const int expected = c.at("exit").get<int>();

  const test::RunResult r = test::run_furrow(args, limits);
  ASSERT_NE(r.exit_code, 125) << "the limits could not be applied (no CAP_SETPCAP?): " << r.err;

  EXPECT_EQ(r.exit_code, expected) << "stderr: " << r.err << "\nstdout: " << r.out;
  const auto after = snapshot(dir);
  if (expected != 0) {
    // One line on stderr, `error: ` first, naming the problem.
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const std::string fragment = expand(c.at("message").get<std::string>(), dir);
    EXPECT_NE(r.err.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << r.err;
    EXPECT_EQ(after, before) << "the failed run changed its folder:\n" << describe_difference(before, after);
  } else {
    // A legitimate input that must work (e.g. non-UTF-8 file names): the named outputs exist.
    for (const auto& o : c.value("creates", json::array())) {
      const fs::path p = dir / expand(o.get<std::string>(), dir);
      EXPECT_TRUE(fs::exists(p)) << p << " was not written; stderr: " << r.err;
    }
  }
  for (const auto& o : c.value("absent", json::array())) {
    const fs::path p = dir / expand(o.get<std::string>(), dir);
    EXPECT_FALSE(fs::exists(fs::symlink_status(p))) << p << " exists after the run";
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputCorpus, ::testing::ValuesIn(load_cases()),
                         [](const auto& info) { return info.param.name; });

// Every command `furrow --help` lists has at least one case (new commands get theirs with them).
TEST(BadInputCorpusCoverage, EveryCommandHasACase) {
  const auto help = test::run_furrow({"--help"});
  ASSERT_EQ(help.exit_code, 0) << help.err;
  std::set<std::string> covered;
  for (const auto& c : load_cases()) {
    if (c.spec.contains("args") && !c.spec["args"].empty()) covered.insert(c.spec["args"][0].get<std::string>());
  }
  std::istringstream lines(help.out);
  std::string line;
  bool in_commands = false;
  std::vector<std::string> missing;
  while (std::getline(lines, line)) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_commands = true;
      continue;
    }
    if (!in_commands || line.size() < 3 || line[0] != ' ') continue;
    std::istringstream words(line);
    std::string name;
    words >> name;
    if (!covered.count(name)) missing.push_back(name);
  }
  EXPECT_TRUE(in_commands) << help.out;
  EXPECT_TRUE(missing.empty()) << "commands without a bad-input case: " << ::testing::PrintToString(missing);
}

}  // namespace
}  // namespace furrow
