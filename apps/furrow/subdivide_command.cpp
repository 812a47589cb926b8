// furrow subdivide: Catmull-Clark subdivision with face-varying UVs (OpenSubdiv) and, optionally,
// displacement along the smooth normals by a height map (docs/subdivision.md).
//
//   furrow subdivide --mesh M.obj [--level N | --auto-level] -o out.obj
//   furrow subdivide --mesh M.obj --displacement D.exr --mid-level X --scale S [--level N | --auto-level] -o out.obj
//   furrow subdivide --identity DIR [--mesh M.obj] [--auto-level] -o out.obj
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/geometry/displacement.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/render/preview.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;

namespace {

struct SubdivideCommand {
  std::string mesh, identity, displacement, output, preview, materials;
  std::optional<double> mid_level, scale;
  std::optional<int> level;
  bool auto_level = false;
  double texels_per_edge = 2.0;
  int max_level = 4;
  std::string boundary = "edges-only", uv_interpolation = "boundaries", seam_rule = "mean";
  bool no_limit = false, force = false;
  std::string view = "front", faces, fit_faces;
  int size = 800;
};

// A height map from a file: 1 channel as it is; RGB(A) as the mean of R, G and B (Blender's
// texture intensity). Values as stored (8/16-bit scaled to [0, 1]), never colour-converted.
ImageF read_height_map(const std::string& path) {
  ImageF img = read_image_float(path).image;
  img.color_space = ColorSpace::data;
  if (img.channels == 1) return img;
  if (img.channels != 3 && img.channels != 4) {
    throw InvalidInput(path + " has " + std::to_string(img.channels) +
                       " channels; a displacement map has 1 (or 3/4, read as the mean of R, G, B)");
  }
  ImageF out(img.height, img.width, 1, ColorSpace::data);
  const std::size_t n = static_cast<std::size_t>(img.width) * img.height;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = &img.pixels[i * img.channels];
    out.pixels[i] = (p[0] + p[1] + p[2]) / 3.0f;
  }
  return out;
}

// The refined faces [first, last) of base faces [a, b): children are grouped by base face.
void refined_range(const std::vector<Index>& parent, Index a, Index b, Index& first, Index& last) {
  first = static_cast<Index>(std::lower_bound(parent.begin(), parent.end(), a) - parent.begin());
  last = static_cast<Index>(std::lower_bound(parent.begin(), parent.end(), b) - parent.begin());
}

void run(const SubdivideCommand& cmd) {
  // Every flag is checked before anything is read or written.
  require(!cmd.mesh.empty() || !cmd.identity.empty(), "give --mesh, --identity or both");
  require(cmd.identity.empty() || cmd.displacement.empty(),
          "give either --identity (its neutral displacement) or --displacement, not both");
  if (!cmd.displacement.empty()) {
    require(cmd.mid_level.has_value() && cmd.scale.has_value(),
            "--displacement needs an explicit --mid-level and --scale (furrow's own height maps: 0 and 1)");
  } else {
    require(!cmd.mid_level && !cmd.scale, "--mid-level and --scale apply to --displacement only");
  }
  require(!(cmd.level && cmd.auto_level), "give either --level or --auto-level, not both");
  const bool has_map = !cmd.displacement.empty() || !cmd.identity.empty();
  require(!cmd.auto_level || has_map, "--auto-level follows a displacement map: give --displacement or --identity");
  SubdivisionOptions so;
  so.level = cmd.level.value_or(2);
  so.boundary = parse_boundary_interpolation(cmd.boundary);
  so.uv_interpolation = parse_uv_interpolation(cmd.uv_interpolation);
  so.limit_surface = !cmd.no_limit;
  validate(so);
  AutoLevelOptions ao;
  ao.texels_per_edge = cmd.texels_per_edge;
  ao.max_level = cmd.max_level;
  require(std::isfinite(ao.texels_per_edge) && ao.texels_per_edge > 0, "--texels-per-edge must be positive");
  require(ao.max_level >= 0 && ao.max_level <= kMaxSubdivisionLevel,
          "--max-level must be 0 to " + std::to_string(kMaxSubdivisionLevel));
  DisplacementOptions dopt;
  dopt.mid_level = cmd.mid_level.value_or(0.0);
  dopt.scale = cmd.scale.value_or(1.0);
  dopt.seam_rule = parse_seam_rule(cmd.seam_rule);
  validate(dopt);
  if (extension_of(cmd.output) != ".obj") throw InvalidInput("-o must be an .obj path; got " + cmd.output);
  PreviewOptions po;
  Index base_faces_first = 0, base_faces_last = 0, base_fit_first = 0, base_fit_last = 0;
  if (!cmd.preview.empty()) {
    const std::string ext = extension_of(cmd.preview);
    if (ext != ".png" && ext != ".tif" && ext != ".tiff" && ext != ".jpg") {
      throw InvalidInput("--preview must be an image path (.png, .tif or .jpg); got " + cmd.preview);
    }
    po.view = parse_preview_view(cmd.view);
    require(cmd.size >= 16 && cmd.size <= 8192, "--size must be between 16 and 8192; got " + std::to_string(cmd.size));
    po.width = po.height = cmd.size;
    if (!cmd.faces.empty()) parse_face_range(cmd.faces, base_faces_first, base_faces_last);
    if (!cmd.fit_faces.empty()) parse_face_range(cmd.fit_faces, base_fit_first, base_fit_last);
  }
  const Overwrite overwrite = overwrite_flag(cmd.force);
  check_output_path(cmd.output, overwrite);
  if (!cmd.preview.empty()) check_output_path(cmd.preview, overwrite);

  // Inputs.
  Mesh mesh;
  ImageF map;
  std::vector<std::string> materials = split_materials(cmd.materials);
  if (!cmd.identity.empty()) {
    Identity id = load_identity(cmd.identity);
    mesh = cmd.mesh.empty() ? std::move(id.neutral) : read_mesh(cmd.mesh);
    if (!cmd.mesh.empty() && !mesh.has_uvs()) {
      throw InvalidInput(cmd.mesh + " has no UVs: the identity's displacement map cannot be placed on it");
    }
    map = std::move(id.maps.displacement_neutral);  // heights: mid-level 0, scale 1
    if (cmd.materials.empty()) materials = id.uv_materials;
  } else {
    mesh = read_mesh(cmd.mesh);
    if (!cmd.displacement.empty()) map = read_height_map(cmd.displacement);
  }
  validate(mesh, cmd.mesh.empty() ? "the identity's neutral mesh" : cmd.mesh);
  dopt.materials = materials;
  ao.materials = materials;
  if (has_map) {
    validate_height_map(map, cmd.displacement.empty() ? "the identity's neutral displacement" : cmd.displacement);
    require(mesh.has_uvs(), (cmd.mesh.empty() ? std::string("the mesh") : cmd.mesh) +
                                " has no UVs: the displacement map cannot be placed on it");
    for (const std::string& m : materials) {
      require(std::find(mesh.material_names.begin(), mesh.material_names.end(), m) != mesh.material_names.end(),
              "material '" + m + "' is not in the mesh");
    }
  }
  std::ostringstream how;
  if (cmd.auto_level) {
    const AutoLevel a = auto_subdivision_level(mesh, map.width, map.height, ao);
    so.level = a.level;
    how << std::setprecision(3) << " (auto: median face side " << a.median_edge_texels << " texels of the "
        << map.width << " x " << map.height << " map -> " << a.subdivided_edge_texels << (a.capped ? ", capped" : "")
        << ")";
  }

  // Subdivide, displace, write.
  const SubdividedMesh sub = subdivide(mesh, so);
  Mesh result;
  float lo = 0, hi = 0;
  if (has_map) {
    DisplacedMesh d = displace(sub, map, dopt);
    if (d.heights.size() > 0) {
      lo = d.heights.minCoeff();
      hi = d.heights.maxCoeff();
    }
    result = std::move(d.mesh);
  } else {
    result = sub.mesh;
  }
  const fs::path obj_tmp = temporary_sibling(cmd.output);
  std::optional<fs::path> png_tmp;
  try {
    write_obj(obj_tmp, result, Overwrite::forbid);
    if (!cmd.preview.empty()) {
      if (base_faces_first != base_faces_last) {
        refined_range(sub.face_parent, base_faces_first, base_faces_last, po.faces_first, po.faces_last);
      }
      if (base_fit_first != base_fit_last) {
        refined_range(sub.face_parent, base_fit_first, base_fit_last, po.fit_first, po.fit_last);
      }
      const ColorsF grey = ColorsF::Constant(result.vertex_count(), 3, 0.8f);
      const Image8 image = render_preview(result, result.positions, grey, po);
      png_tmp = temporary_sibling(cmd.preview);
      write_image(*png_tmp, image, Overwrite::forbid);
    }
  } catch (...) {
    std::error_code ec;
    fs::remove(obj_tmp, ec);
    if (png_tmp) fs::remove(*png_tmp, ec);
    throw;
  }
  if (png_tmp) commit_temporary(*png_tmp, cmd.preview);
  commit_temporary(obj_tmp, cmd.output);

  std::cout << "subdivided " << mesh.face_count() << " faces to level " << so.level << how.str() << ": "
            << result.vertex_count() << " vertices, " << result.face_count() << " faces";
  if (has_map) std::cout << "; displaced by heights " << lo << " .. " << hi << " (mesh units)";
  std::cout << "; wrote " << cmd.output;
  if (!cmd.preview.empty()) std::cout << " and " << cmd.preview;
  std::cout << "\n";
}

}  // namespace

void add_subdivide_command(CLI::App& app) {
  auto cmd = std::make_shared<SubdivideCommand>();
  CLI::App* sub = app.add_subcommand(
      "subdivide", "Catmull-Clark subdivision with UVs (OpenSubdiv), optionally displaced along the normals by a height map");
  sub->add_option("--mesh", cmd->mesh, "Mesh to subdivide (.obj, .gltf, .glb); default: the identity's neutral mesh");
  sub->add_option("--identity", cmd->identity,
                  "Identity directory: displace by its neutral displacement (heights) over its UV faces");
  sub->add_option("--displacement", cmd->displacement,
                  "Height map (EXR, TIFF, PNG; 1 channel, or RGB read as the mean of R, G, B)");
  sub->add_option("--mid-level", cmd->mid_level, "Map value of zero height (Blender's Midlevel); required with --displacement");
  sub->add_option("--scale", cmd->scale,
                  "Mesh units per map unit, height = (value - mid-level) * scale (Blender's Strength); required with --displacement");
  sub->add_option("--materials", cmd->materials,
                  "Faces that own the map, comma-separated (default: the identity's UV materials, else all)");
  sub->add_option("--level", cmd->level, "Subdivision level 0..6 (default 2, Blender's render default)");
  sub->add_flag("--auto-level", cmd->auto_level, "Choose the level from the map's texel density (docs/subdivision.md)");
  sub->add_option("--texels-per-edge", cmd->texels_per_edge, "--auto-level: target median edge length in texels (default 2)");
  sub->add_option("--max-level", cmd->max_level, "--auto-level: highest level (default 4)");
  sub->add_option("--boundary", cmd->boundary,
                  "edges-only (default, Blender 'All') or edges-and-corners (Blender 'Keep Corners')");
  sub->add_option("--uv-interpolation", cmd->uv_interpolation,
                  "smooth, corners-only, corners-plus1, corners-plus2, boundaries (default, Blender 'Keep Boundaries') or linear");
  sub->add_flag("--no-limit", cmd->no_limit, "Keep the level-N control points instead of the limit surface");
  sub->add_option("--seam-rule", cmd->seam_rule,
                  "Height of a vertex on a UV seam: mean (default) of its UVs' samples, or first-corner (Blender's Displace)");
  sub->add_option("-o,--output", cmd->output, "Output mesh (.obj): quads, per-corner UVs, materials")->required();
  sub->add_option("--preview", cmd->preview, "Also render the result to this image (.png)");
  sub->add_option("--view", cmd->view, "--preview: front, side (= left), left, right, back, top, bottom, three-quarter");
  sub->add_option("--size", cmd->size, "--preview: width and height in pixels (default 800)");
  sub->add_option("--faces", cmd->faces, "--preview: draw only the children of base faces FIRST:LAST");
  sub->add_option("--fit-faces", cmd->fit_faces, "--preview: fit the view to the children of base faces FIRST:LAST");
  sub->add_flag("--force", cmd->force, "Overwrite the outputs if they exist");
  sub->callback([cmd] { run(*cmd); });
}

}  // namespace furrow::cli
