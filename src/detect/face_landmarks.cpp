#include <furrow/core/error.h>
#include <furrow/detect/face_landmarks.h>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>
#include <dlib/serialize.h>

#include <algorithm>
#include <cmath>

namespace furrow {

std::filesystem::path default_dlib_shape_predictor() { return FURROW_DLIB_SHAPE_PREDICTOR; }

struct FaceLandmarkDetector::Impl {
  FaceDetectorOptions options;
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
};

FaceLandmarkDetector::FaceLandmarkDetector(const FaceDetectorOptions& options) : impl_(std::make_unique<Impl>()) {
  require(options.upsample >= 0 && options.upsample <= 3,
          "upsample must be 0 to 3; got " + std::to_string(options.upsample));
  require(std::isfinite(options.adjust_threshold), "adjust_threshold must be finite");
  impl_->options = options;
  const std::filesystem::path& model = options.shape_predictor;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model, ec)) {
    throw IoError("cannot open the dlib shape predictor " + model.string() +
                  ": no such file (install the Debian package libdlib-data, or pass the model's path)");
  }
  try {
    dlib::deserialize(model.string()) >> impl_->predictor;
  } catch (const std::exception& e) {
    throw IoError("cannot read the dlib shape predictor " + model.string() + ": " + e.what());
  }
  require(impl_->predictor.num_parts() == 68,
          "the shape predictor " + model.string() + " predicts " + std::to_string(impl_->predictor.num_parts()) +
              " points; furrow needs the 68-point iBUG model");
}

FaceLandmarkDetector::~FaceLandmarkDetector() = default;
FaceLandmarkDetector::FaceLandmarkDetector(FaceLandmarkDetector&&) noexcept = default;
FaceLandmarkDetector& FaceLandmarkDetector::operator=(FaceLandmarkDetector&&) noexcept = default;

std::vector<FaceDetection> FaceLandmarkDetector::detect(const Image8& image) {
  require(image.height > 0 && image.width > 0, "cannot detect faces in an empty image");
  require(image.pixels.size() == static_cast<std::size_t>(image.height) * image.width * image.channels,
          "the image has " + std::to_string(image.pixels.size()) + " values for " + std::to_string(image.height) +
              " x " + std::to_string(image.width) + " x " + std::to_string(image.channels));
  require(image.channels >= 1 && image.channels <= 4,
          "the image has " + std::to_string(image.channels) + " channels; expected 1 to 4 (grey, grey + alpha, RGB, RGBA)");

  dlib::array2d<dlib::rgb_pixel> img(image.height, image.width);
  const bool grey = image.channels < 3;
  for (Index y = 0; y < image.height; ++y) {
    for (Index x = 0; x < image.width; ++x) {
      const std::uint8_t r = image.at(y, x, 0);
      img[y][x] = grey ? dlib::rgb_pixel(r, r, r) : dlib::rgb_pixel(r, image.at(y, x, 1), image.at(y, x, 2));
    }
  }

  // As dlib's Python binding does: detect on an upsampled copy, map the boxes back, and run the shape
  // predictor on the original pixels.
  std::vector<dlib::rect_detection> found;
  const int up = impl_->options.upsample;
  if (up == 0) {
    impl_->detector(img, found, impl_->options.adjust_threshold);
  } else {
    dlib::pyramid_down<2> pyramid;
    dlib::array2d<dlib::rgb_pixel> upsampled;
    dlib::pyramid_up(img, upsampled, pyramid);
    for (int i = 1; i < up; ++i) dlib::pyramid_up(upsampled, pyramid);
    impl_->detector(upsampled, found, impl_->options.adjust_threshold);
    for (auto& d : found) d.rect = pyramid.rect_down(d.rect, static_cast<unsigned>(up));
  }

  std::vector<FaceDetection> faces;
  for (const auto& d : found) {
    const dlib::full_object_detection shape = impl_->predictor(img, d.rect);
    FaceDetection face;
    face.left = static_cast<double>(d.rect.left());
    face.top = static_cast<double>(d.rect.top());
    face.right = static_cast<double>(d.rect.right());
    face.bottom = static_cast<double>(d.rect.bottom());
    face.score = d.detection_confidence;
    face.landmarks.resize(static_cast<Eigen::Index>(shape.num_parts()), 2);
    for (unsigned long i = 0; i < shape.num_parts(); ++i) {
      face.landmarks(static_cast<Eigen::Index>(i), 0) = static_cast<double>(shape.part(i).x());
      face.landmarks(static_cast<Eigen::Index>(i), 1) = static_cast<double>(shape.part(i).y());
    }
    faces.push_back(std::move(face));
  }
  std::stable_sort(faces.begin(), faces.end(), [](const FaceDetection& a, const FaceDetection& b) { return a.area() > b.area(); });
  return faces;
}

}  // namespace furrow
