#pragma once
/// \file
/// A real-data-trained face landmark detector as a client of furrow's metrics: dlib's HOG frontal face
/// detector followed by its 68-point shape predictor (Kazemi and Sullivan's ensemble of regression trees,
/// trained on iBUG 300-W), from Debian's libdlib-dev and libdlib-data.
///
/// Landmarks are dlib's pixel coordinates (x right, y down, pixel centres at integers), in the iBUG
/// 68-point order, 0-based.

#include <furrow/core/image.h>
#include <furrow/core/types.h>

#include <filesystem>
#include <memory>
#include <vector>

namespace furrow {

/// Where Debian's libdlib-data installs the 68-point model.
std::filesystem::path default_dlib_shape_predictor();

/// Settings of FaceLandmarkDetector.
struct FaceDetectorOptions {
  std::filesystem::path shape_predictor = default_dlib_shape_predictor();  ///< a dlib shape_predictor .dat
  int upsample = 1;        ///< times the image is doubled before detection (dlib's examples use 1; faces
                           ///< need about 80 x 80 pixels after upsampling); 0 .. 3
  double adjust_threshold = 0.0;  ///< added to the detector's threshold; lower finds more (and worse) faces
};

/// One detected face.
struct FaceDetection {
  double left = 0, top = 0, right = 0, bottom = 0;  ///< the detector's box, pixels
  double score = 0;                                   ///< the detector's confidence
  MatrixX2dR landmarks;                               ///< 68 x 2, pixels
  double area() const { return (right - left) * (bottom - top); }
};

/// The detector and the shape predictor, loaded once and used for many images.
class FaceLandmarkDetector {
public:
  /// Loads the shape predictor. \throws IoError if the model file is missing or cannot be read;
  ///   InvalidInput for bad options or a model that does not predict 68 points.
  explicit FaceLandmarkDetector(const FaceDetectorOptions& options = {});
  ~FaceLandmarkDetector();
  FaceLandmarkDetector(FaceLandmarkDetector&&) noexcept;
  FaceLandmarkDetector& operator=(FaceLandmarkDetector&&) noexcept;

  /// Every face in `image` (H x W x C, 8-bit; C = 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA), largest box
  /// first, each with its 68 landmarks. An image without faces gives an empty vector.
  /// \throws InvalidInput for an empty or inconsistent image or an unsupported channel count.
  std::vector<FaceDetection> detect(const Image8& image);

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace furrow
