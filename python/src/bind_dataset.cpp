// Datasets (include/furrow/dataset/dataset.h, dataset_config.h): what `furrow dataset` and `furrow
// check` do, from Python, with the same files and bytes.
#include "numpy_support.h"

#include <furrow/dataset/dataset.h>
#include <furrow/dataset/dataset_config.h>

#include <pybind11/functional.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <string>

namespace furrow::python {
namespace {

// A config given as a path (str or os.PathLike) or as a dict (JSON-serialised by Python's json, its
// relative paths resolved against `base`).
DatasetConfig config_from(py::handle config, const std::filesystem::path& base) {
  if (py::isinstance<py::dict>(config)) {
    const std::string text = py::module_::import("json").attr("dumps")(config).cast<std::string>();
    return parse_dataset_config(text, "config", std::filesystem::absolute(base));
  }
  return read_dataset_config(py::module_::import("os").attr("fspath")(config).cast<std::string>());
}

}  // namespace

void bind_dataset(py::module_& m) {
  m.def(
      "generate_dataset",
      [](py::handle config, const std::filesystem::path& out, int jobs, std::int64_t shard_index, std::int64_t shard_count,
         bool ablation_pairs, bool force, const std::function<void(py::dict)>& progress, const std::filesystem::path& base) {
        const DatasetConfig c = config_from(config, base.empty() ? std::filesystem::current_path() : base);
        GenerateOptions o;
        o.jobs = jobs;
        o.shard.index = shard_index;
        o.shard.count = shard_count;
        o.ablation_pairs = ablation_pairs;
        o.force = force;
        // After each sample: the caller's progress (with the GIL), then Ctrl-C stops the run there
        // (what is finished stays finished; a rerun resumes).
        o.progress = [&](const DatasetProgress& p) {
          py::gil_scoped_acquire gil;
          if (progress) {
            py::dict d;
            d["done"] = p.done;
            d["total"] = p.total;
            d["skipped"] = p.skipped;
            d["seconds"] = p.seconds;
            progress(d);
          }
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        };
        GenerateResult r;
        {
          py::gil_scoped_release release;
          r = generate_dataset(c, out, o);
        }
        py::dict d;
        d["rendered"] = r.rendered;
        d["skipped"] = r.skipped;
        d["identities"] = r.identities;
        d["texture_sources"] = r.texture_sources;
        d["manifest_written"] = r.manifest_written;
        return d;
      },
      py::arg("config"), py::arg("out"), py::arg("jobs") = 1, py::arg("shard_index") = 0, py::arg("shard_count") = 1,
      py::arg("ablation_pairs") = false, py::arg("force") = false, py::arg("progress") = nullptr,
      py::arg("base") = std::filesystem::path(),
      "Generates (or resumes) a dataset as `furrow dataset` does, the same bytes for the same config and seed "
      "(docs/dataset.md). `config`: a config file's path, or a dict (relative paths against `base`, default the "
      "working folder). `progress(dict)` after each sample: done, total, skipped, seconds. Returns a dict: "
      "rendered, skipped, identities, texture_sources, manifest_written. Ctrl-C stops after the next sample; "
      "a rerun resumes.");
  m.def(
      "check_dataset",
      [](const std::filesystem::path& dir) {
        DatasetCheck c;
        {
          py::gil_scoped_release release;
          c = check_dataset(dir);
        }
        py::dict d;
        d["samples"] = c.samples;
        d["complete"] = c.complete;
        d["problems"] = c.problems;
        d["ok"] = c.ok();
        return d;
      },
      py::arg("dir"),
      "What `furrow check` finds: samples, complete, problems (one line each), ok.");
}

}  // namespace furrow::python
