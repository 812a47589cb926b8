# The Python module (python/): pybind11 from Debian's pybind11-dev, built for Debian's own Python
# (/usr/bin/python3, the one Blender 3.4 uses). Another python3 earlier on the PATH (pyenv, conda)
# would make pybind11's Python search pick it or fail, so /usr/bin/python3 is the default here;
# pass -DPYTHON_EXECUTABLE=... to build for another interpreter (it needs numpy and its headers).
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the furrow module is built for")
endif()
find_package(pybind11 CONFIG QUIET)
option(FURROW_BUILD_PYTHON "Build the Python module (needs Debian's pybind11-dev and python3-dev)" ${pybind11_FOUND})
if(FURROW_BUILD_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "FURROW_BUILD_PYTHON needs pybind11: install the Debian packages 'pybind11-dev' and "
                      "'python3-dev' (scripts/setup.sh installs everything), or configure with -DFURROW_BUILD_PYTHON=OFF")
endif()
