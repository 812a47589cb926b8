# core: mesh, image, errors (Eigen only)
add_library(furrow_core
  core/error.cpp
  core/mesh.cpp
  core/atomic_file.cpp)
target_include_directories(furrow_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(furrow_core PUBLIC Eigen3::Eigen)
furrow_target_defaults(furrow_core)

# geometry: topology, tension, welding, primitives
add_library(furrow_geometry
  geometry/topology.cpp
  geometry/tension.cpp
  geometry/weld.cpp
  geometry/primitives.cpp)
target_link_libraries(furrow_geometry PUBLIC furrow_core PRIVATE TBB::tbb)
furrow_target_defaults(furrow_geometry)
# sqrt without errno, and comparisons that may not trap, let the compiler issue packed sqrtpd and
# branch-free blends; the results are the same IEEE values (furrow never reads FP exception flags).
set_source_files_properties(geometry/tension.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

# render: preview rasteriser for pictures of per-vertex fields
add_library(furrow_render
  render/preview.cpp)
target_link_libraries(furrow_render PUBLIC furrow_core PRIVATE TBB::tbb)
furrow_target_defaults(furrow_render)

# io: the only layer that links file-format libraries
add_library(furrow_io
  io/obj.cpp
  io/gltf.cpp
  io/ply.cpp
  io/image_io.cpp
  io/vertex_mask.cpp
  io/tension_csv.cpp)
target_link_libraries(furrow_io PUBLIC furrow_core furrow_geometry
  PRIVATE TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
furrow_target_defaults(furrow_io)
