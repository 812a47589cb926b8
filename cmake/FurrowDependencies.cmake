# Every dependency comes from a Debian -dev package through find_package. A missing one stops configure
# with the apt package to install (scripts/setup.sh installs them all).
macro(furrow_require pkg apt)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "furrow needs ${pkg}: install the Debian package '${apt}' (scripts/setup.sh installs everything)")
  endif()
endmacro()

furrow_require(Eigen3 libeigen3-dev 3.3 NO_MODULE)
furrow_require(TBB libtbb-dev)
furrow_require(nlohmann_json nlohmann-json3-dev)
furrow_require(TinyGLTF libtinygltf-dev)
# Image files through the codecs' own libraries (src/io/image_codecs.h). Not OpenImageIO: Debian's
# build loads 260 shared libraries (ffmpeg, GDAL, OpenVDB, DCMTK), 0.8 s of CPU at every process start.
furrow_require(PNG libpng-dev)
furrow_require(JPEG libjpeg-dev)
furrow_require(TIFF libtiff-dev)
furrow_require(OpenEXR libopenexr-dev 3 CONFIG)
furrow_require(CLI11 libcli11-dev)
furrow_require(dlib libdlib-dev)
furrow_require(OpenCV libopencv-dev COMPONENTS core imgproc video)

# dlib's 68-point shape predictor (package libdlib-data); read at run time by furrow_detect.
set(FURROW_DLIB_SHAPE_PREDICTOR "/usr/share/dlib/shape_predictor_68_face_landmarks.dat" CACHE FILEPATH
    "dlib's 68-point shape predictor (Debian package libdlib-data)")
# Embree 3 for ray queries (closest point, visibility, path tracing): target `embree`.
furrow_require(embree libembree-dev 3)
# OpenSubdiv through cmake/FindOpenSubdiv.cmake (Debian's config file is broken): OpenSubdiv::osdCPU.
furrow_require(OpenSubdiv libosd-dev MODULE)
