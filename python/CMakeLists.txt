# The `furrow` Python module: one extension module built into <build>/python/, so that
#   PYTHONPATH=<build>/python /usr/bin/python3 -c "import furrow"
# works from the build tree, and `cmake --install <build> --component python` puts it into the
# interpreter's site-packages (docs/python.md).
pybind11_add_module(furrow_python MODULE NO_EXTRAS
  src/module.cpp
  src/numpy_support.cpp
  src/bind_core.cpp
  src/bind_tension.cpp
  src/bind_texel_map.cpp
  src/bind_wrinkle_synthesis.cpp
  src/bind_io.cpp
  src/bind_model.cpp
  src/bind_render.cpp
  src/bind_regions.cpp
  src/bind_fit.cpp
  src/bind_dataset.cpp)
target_link_libraries(furrow_python PRIVATE furrow_core furrow_geometry furrow_texture furrow_io furrow_model furrow_render furrow_fit
  furrow_dataset furrow_dataset_config)
furrow_target_defaults(furrow_python)
target_compile_definitions(furrow_python PRIVATE FURROW_VERSION="${PROJECT_VERSION}")
set_target_properties(furrow_python PROPERTIES
  OUTPUT_NAME furrow
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Where `cmake --install` puts the module: the site-packages directory of PYTHON_EXECUTABLE
# (on Debian, /usr/local/lib/python3.11/dist-packages for prefix /usr/local, which both
# /usr/bin/python3 and Debian's Blender search), relative to the install prefix.
if(NOT DEFINED FURROW_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${PYTHON_EXECUTABLE} -c
      "import sysconfig; print(sysconfig.get_path('platlib', vars={'base': '', 'platbase': ''}).lstrip('/'))"
    OUTPUT_VARIABLE _furrow_site OUTPUT_STRIP_TRAILING_WHITESPACE)
  # Debian's sysconfig says lib/python3/dist-packages (the dpkg location); /usr/local installs go
  # to lib/python3.X/dist-packages, which is on Debian's sys.path.
  if(_furrow_site MATCHES "^local/")
    string(REGEX REPLACE "^local/" "" _furrow_site "${_furrow_site}")
  endif()
  if(_furrow_site MATCHES "python3/dist-packages$")
    set(_furrow_site "lib/python${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR}/dist-packages")
  endif()
  set(FURROW_PYTHON_INSTALL_DIR "${_furrow_site}" CACHE STRING
      "Install directory of the Python module, relative to CMAKE_INSTALL_PREFIX")
endif()
install(TARGETS furrow_python LIBRARY DESTINATION ${FURROW_PYTHON_INSTALL_DIR} COMPONENT python)

if(FURROW_BUILD_TESTS)
  enable_testing()  # this folder is added before the top level's enable_testing()
  # pytest through CTest, on the module in this build tree; the CLI is what results are compared to.
  add_test(NAME python_tests
    COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};FURROW_CLI=$<TARGET_FILE:furrow>;FURROW_TEST_SHARED_DIR=${FURROW_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1;FURROW_TESTS_NO_SKIP=$<BOOL:${FURROW_REQUIRE_PYTHON}>"
    TIMEOUT 600)

  # The Blender add-on, headless, on this build's module (skipped with a message without Blender, or
  # failed with it under FURROW_REQUIRE_BLENDER).
  add_test(NAME blender_addon_test
    COMMAND ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/blender/tests/run_addon_test.py)
  set_tests_properties(blender_addon_test PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};FURROW_CLI=$<TARGET_FILE:furrow>;FURROW_TEST_SHARED_DIR=${FURROW_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1;FURROW_REQUIRE_BLENDER=$<BOOL:${FURROW_REQUIRE_BLENDER}>"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
