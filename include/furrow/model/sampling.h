#pragma once
/// \file
/// Drawing faces from documented priors, and replaying captured blendshape weights on a model.
///
/// Every draw is a pure function of (seed, index): sample `i` of seed `s` is the same whatever the
/// count, order or machine, so datasets can be sharded and resumed. The generator is
/// `std::mt19937_64` (its output is fixed by the C++ standard) with furrow's own distributions
/// (the `std::` ones differ between standard libraries); the normal draws use a logarithm built from
/// IEEE-exact operations only, so the same seed gives the same coefficients on every platform.
/// The priors and their statistics are in docs/model.md.

#include <furrow/model/face_model.h>

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace furrow {

/// Deterministic random numbers for sampling.
class Rng {
public:
  /// A generator seeded with `seed` (mt19937_64's own seeding).
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  /// The generator of stream (seed, a, b): mt19937_64 seeded with splitmix64 of the three, so
  /// neighbouring indices give unrelated streams.
  static Rng for_stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b);

  std::uint64_t next() { return engine_(); }
  /// Uniform in [0, 1), 53 random bits.
  double uniform();
  /// Uniform in [low, high).
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  /// True with probability p.
  bool bernoulli(double p) { return uniform() < p; }
  /// Standard normal (Marsaglia's polar method).
  double normal();
  /// Normal with standard deviation `sigma` conditioned on |x| <= limit (by rejection).
  /// \throws InvalidInput if sigma < 0 or limit <= 0.
  double truncated_normal(double sigma, double limit);

private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// ln(x) from + - * / and frexp only, so the result has the same bits on every IEEE-754 machine.
/// Accurate to about 2 ulp. \throws InvalidInput unless x > 0 and finite.
double portable_log(double x);

/// Identity coefficients: beta_k = scale * mode_scale_k * z_k, z_k standard normal truncated to
/// |z_k| <= truncation. ICT-FaceKit's and the Surrey model's modes are scaled so that N(0, 1) is the
/// model's own distribution.
struct IdentityPrior {
  double scale = 1.0;
  double truncation = 3.0;
  std::vector<double> mode_scales;  ///< per mode; empty = 1 for every mode, else one per mode
};

/// The weight of an active group: 1 with probability p_full, else uniform in [low, high).
struct IntensityPrior {
  double low = 0.2;
  double high = 1.0;
  double p_full = 0.0;
};

/// How a group of expression shapes is drawn.
enum class GroupKind {
  pair,     ///< `name_L` and `name_R` (or `name` alone where the model does not split it)
  single,   ///< the shape `name`
  coupled,  ///< every shape in `members` gets the same weight (e.g. both eyes' gaze shapes)
};

struct ExpressionGroupPrior {
  std::string name;
  GroupKind kind = GroupKind::single;
  std::vector<std::string> members;  ///< coupled groups only
  double rate = 0.1;                 ///< probability that the group is active in a sample
  double one_sided = 0.0;            ///< pairs: probability that only one side, either equally, is active
  double asymmetry = 0.0;            ///< pairs, both sides: side weight = a * (1 - asymmetry * u), u ~ U(0, 1)
  IntensityPrior intensity;
};

/// Expression prior: groups drawn independently, except that the groups of one exclusive set are
/// drawn as one categorical choice (group g with probability g.rate, none with 1 - the sum).
/// Shapes of the model that no group names get `default_pair` (if their `_L` / `_R` partner exists)
/// or `default_single`.
struct ExpressionPrior {
  std::vector<ExpressionGroupPrior> groups;
  std::vector<std::vector<std::string>> exclusive;  ///< sets of group names
  ExpressionGroupPrior default_pair;
  ExpressionGroupPrior default_single;

  /// furrow's default prior over ARKit-style names (ICT-FaceKit, facecap): sparse, left/right
  /// correlated, with blinks, winks and squints common. The table is in docs/model.md.
  static ExpressionPrior arkit_defaults();
};

/// Head pose in degrees. The rotation is R = Ry(yaw) Rx(pitch) Rz(roll) about the model's origin,
/// ICT axes (Y up, +Z out of the face, +X the subject's left): yaw > 0 turns the face toward +X,
/// pitch > 0 tips it down, roll > 0 tilts the top of the head toward -X.
struct HeadPose {
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

/// Row-major 3 x 3 rotation of a pose.
Eigen::Matrix3d rotation_matrix(const HeadPose& pose);

/// Each angle: normal with standard deviation sigma_deg, truncated to |angle| <= limit_deg.
struct AnglePrior {
  double sigma_deg;
  double limit_deg;
};

struct PosePrior {
  AnglePrior yaw{20.0, 60.0};
  AnglePrior pitch{10.0, 30.0};
  AnglePrior roll{5.0, 15.0};
};

/// A head pose drawn from `prior`: yaw, then pitch, then roll, each Rng::truncated_normal(sigma,
/// limit). The sampler (stream 3 of each sample) and `furrow render --random-pose` draw with it.
HeadPose draw_head_pose(const PosePrior& prior, Rng& rng);

struct SamplingOptions {
  IdentityPrior identity;
  ExpressionPrior expression = ExpressionPrior::arkit_defaults();
  PosePrior pose;
  bool sample_identity = true;    ///< false: identity coefficients 0 (the mean face)
  bool sample_expression = true;  ///< false: expression weights 0 (neutral)
  bool sample_pose = true;        ///< false: pose 0
};

/// One drawn face.
struct FaceSample {
  std::uint64_t seed = 0;
  std::int64_t index = 0;
  VectorXf identity;    ///< one per identity mode
  VectorXf expression;  ///< one per expression shape, in [0, 1]
  HeadPose pose;
};

/// A group of the prior as resolved on one model's expression names.
struct ResolvedGroup {
  ExpressionGroupPrior prior;
  std::vector<Index> members;  ///< expression indices; pairs: {left, right} or {shape}
  Index exclusive_set = -1;    ///< index into ExpressionPrior::exclusive, or -1
};

/// Draws faces for one model.
class FaceSampler {
public:
  /// \throws InvalidInput if the prior is inconsistent: rates outside [0, 1], an exclusive set whose
  /// rates sum above 1 or that names an unknown group, intensities outside [0, 1], asymmetry
  /// outside [0, 1], mode_scales of the wrong length, a shape claimed by two groups.
  FaceSampler(const FaceModel& model, const SamplingOptions& options = {});
  FaceSampler(const std::vector<std::string>& expression_names, Index identity_count,
              const SamplingOptions& options = {});

  /// Sample `index` of `seed`. Identity, expression and pose use separate streams.
  FaceSample sample(std::uint64_t seed, std::int64_t index) const;

  const std::vector<ResolvedGroup>& groups() const { return groups_; }
  const SamplingOptions& options() const { return options_; }

private:
  void draw_expression(Rng& rng, VectorXf& w) const;

  SamplingOptions options_;
  Index identity_count_ = 0;
  Index expression_count_ = 0;
  std::vector<ResolvedGroup> groups_;
};

/// Captured weights on one set of names mapped onto a model's expression names:
/// `target = matrix * source`.
struct ExpressionMapping {
  std::vector<std::string> source, target;
  Eigen::MatrixXf matrix;                      ///< #target x #source
  std::vector<std::string> unmapped_source;    ///< source names that drive nothing (e.g. tongueOut on ICT)
  std::vector<std::string> undriven_target;    ///< target shapes no source drives (stay 0)

  /// Target weights for one frame of source weights. \throws InvalidInput on a length mismatch.
  VectorXf apply(CoefficientsRef source_weights) const;
};

/// The mapping by names: the same name drives its shape with factor 1; a source name `X` that the
/// target splits into `X_L` and `X_R` drives both (ARKit browInnerUp, cheekPuff -> ICT-FaceKit);
/// source `X_L` and `X_R` drive an unsplit target `X` with 1/2 each. Names are compared exactly.
ExpressionMapping map_expressions(const std::vector<std::string>& source, const std::vector<std::string>& target);

}  // namespace furrow
