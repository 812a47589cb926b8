// furrow check: is a dataset folder complete and consistent (docs/dataset.md)?
#include <furrow/dataset/dataset.h>

#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw IoError("cannot read " + p.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

DatasetCheck check_dataset(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw IoError(dir.string() + ": not a folder");
  if (!fs::exists(dir / "dataset.json"))
    throw InvalidInput(dir.string() + ": no dataset.json (not a furrow dataset, or its generation never started)");
  DatasetCheck r;
  json d;
  DatasetConfig c;
  std::vector<std::string> variants;
  try {
    d = json::parse(slurp(dir / "dataset.json"));
    c = parse_dataset_config(d.at("config").dump(), (dir / "dataset.json").string());
    variants = d.at("variants").get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    throw InvalidInput((dir / "dataset.json").string() + ": malformed (" + std::string(e.what()) + ")");
  }
  r.samples = c.count;
  auto problem = [&](const std::string& s) {
    if (r.problems.size() < 1000) r.problems.push_back(s);
    else if (r.problems.size() == 1000) r.problems.push_back("... (more problems not listed)");
  };

  // temporaries and unknown files
  std::set<std::string> known = {"dataset.json", "manifest.json", "shards"};
  for (const std::string& v : variants)
    if (!v.empty()) known.insert(v);
  for (const std::string& v : variants) {
    const fs::path sub = v.empty() ? dir : dir / v;
    if (!fs::is_directory(sub)) {
      problem(v + "/: missing");
      continue;
    }
    for (const auto& e : fs::directory_iterator(sub)) {
      const std::string name = e.path().filename().string();
      if (name.find(".tmp-") != std::string::npos) problem((v.empty() ? "" : v + "/") + name + ": temporary file left");
    }
  }

  // every sample
  std::map<std::string, std::pair<std::uintmax_t, bool>> present;  // relative name -> size
  for (std::int64_t i = 0; i < c.count; ++i) {
    bool complete = true;
    for (const std::string& v : variants) {
      const fs::path sub = v.empty() ? dir : dir / v;
      const std::string pre = v.empty() ? "" : v + "/";
      const std::vector<std::string> files = sample_files(i);
      for (const std::string& f : files) {
        if (!fs::exists(sub / f)) {
          problem(pre + f + ": missing");
          complete = false;
        }
      }
      if (!complete) continue;
      try {
        const Image8 img = read_image8(sub / files[0]);
        if (img.width != c.size || img.height != c.size)
          problem(pre + files[0] + ": " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  "; the config says " + std::to_string(c.size));
        const Image8 seg = read_image8(sub / files[1]);
        if (seg.width != c.size || seg.height != c.size || seg.channels != 1)
          problem(pre + files[1] + ": not a " + std::to_string(c.size) + "x" + std::to_string(c.size) + " one-channel image");
        std::istringstream l(slurp(sub / files[2]));
        std::string line;
        int n = 0;
        while (std::getline(l, line)) {
          if (line.empty()) continue;
          std::istringstream ls(line);
          double x = 0, y = 0;
          std::string rest;
          if (!(ls >> x >> y) || (ls >> rest) || !std::isfinite(x) || !std::isfinite(y)) {
            problem(pre + files[2] + ":" + std::to_string(n + 1) + ": not two finite numbers");
            complete = false;
            break;
          }
          if (x < 0 || y < 0 || x > c.size || y > c.size)
            problem(pre + files[2] + ":" + std::to_string(n + 1) + ": landmark (" + std::to_string(x) + ", " +
                    std::to_string(y) + ") outside the " + std::to_string(c.size) + "x" + std::to_string(c.size) + " image");
          ++n;
        }
        if (n != 70) problem(pre + files[2] + ": " + std::to_string(n) + " landmarks; expected 70");
        const json m = json::parse(slurp(sub / files.back()));
        if (m.value("index", std::int64_t{-1}) != i) problem(pre + files.back() + ": does not name sample " + std::to_string(i));
        // every label is one of the classes the sample's metadata lists
        if (m.contains("segmentation_classes") && m["segmentation_classes"].is_object() && seg.channels == 1) {
          std::array<bool, 256> listed{};
          for (const auto& [k, v] : m["segmentation_classes"].items()) {
            const int value = std::atoi(k.c_str());
            if (value >= 0 && value < 256) listed[static_cast<std::size_t>(value)] = true;
          }
          std::int64_t bad = 0;
          std::size_t first = 0;
          for (std::size_t p = 0; p < seg.pixels.size(); ++p)
            if (!listed[seg.pixels[p]] && bad++ == 0) first = p;
          if (bad > 0)
            problem(pre + files[1] + ": " + std::to_string(bad) + " pixels of classes its " + files.back() +
                    " does not list (the first, class " + std::to_string(seg.pixels[first]) + ", at x " +
                    std::to_string(first % static_cast<std::size_t>(seg.width)) + ", y " +
                    std::to_string(first / static_cast<std::size_t>(seg.width)) + ")");
        }
      } catch (const std::exception& e) {
        problem(pre + files[0].substr(0, 6) + ": unreadable (" + std::string(e.what()) + ")");
        complete = false;
      }
    }
    if (complete) ++r.complete;
  }

  // the manifest
  if (!fs::exists(dir / "manifest.json")) {
    std::string why = "manifest.json: missing";
    if (fs::is_directory(dir / "shards")) {
      int done = 0;
      for (const auto& e : fs::directory_iterator(dir / "shards")) done += e.path().extension() == ".done";
      why += " (" + std::to_string(done) + " shard(s) done; it is written when the last shard finishes)";
    }
    problem(why);
  } else {
    try {
      const json m = json::parse(slurp(dir / "manifest.json"));
      if (m.at("count").get<std::int64_t>() != c.count) problem("manifest.json: count differs from dataset.json");
      if (m.at("dataset_json_fnv1a64").get<std::string>() != file_fnv1a64(dir / "dataset.json"))
        problem("manifest.json: made for another dataset.json");
      const json& s = m.at("samples");
      if (static_cast<std::int64_t>(s.size()) != c.count)
        problem("manifest.json: lists " + std::to_string(s.size()) + " samples; the config has " + std::to_string(c.count));
      for (const json& e : s) {
        for (const json& f : e.at("files")) {
          const std::string name = f.at("file").get<std::string>();
          const fs::path p = dir / name;
          if (!fs::exists(p)) continue;  // reported above
          if (fs::file_size(p) != f.at("bytes").get<std::uintmax_t>()) problem(name + ": size differs from manifest.json");
          else if (file_fnv1a64(p) != f.at("fnv1a64").get<std::string>()) problem(name + ": content differs from manifest.json");
        }
      }
    } catch (const json::exception& e) {
      problem("manifest.json: malformed (" + std::string(e.what()) + ")");
    }
  }
  return r;
}

}  // namespace furrow
