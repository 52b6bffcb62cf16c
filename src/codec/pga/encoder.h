// One segment's encoder (a segment is a clip of its own), with a model of its own or a given
// one. Its stages, a file each: prepare.cpp (the source's signals, the model, the bound's steps),
// rate_search.cpp (candidates and their step multiplier), trial.cpp (one encoding, decoded as the
// decoder does), compensation.cpp (each joint coded under its decoded parent),
// step_refinement.cpp (rotation steps raised axis by axis) and detail_choice.cpp (the finest
// residual symbols chosen frame by frame).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "codec/error_target.h"
#include "codec/pga/detail_choice.h"
#include "codec/pga/layout.h"
#include "codec/pga/params.h"
#include "codec/pga/symbol_plans.h"
#include "codec/pga/trial.h"
#include "codec/pga_codec.h"
#include "codec/pose_model.h"
#include "codec/step_allocation.h"
#include "math/pyramid.h"
#include "motion/clip.h"
#include "motion/metrics.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

// The segment's signals as the streams code them (prepare.cpp).
struct Source {
  const motion::Skeleton& skeleton;
  const motion::Clip& clip;
  SkeletonLayout layout;
  std::vector<Eigen::Vector3d> root_position;
  std::vector<Eigen::Quaterniond> root_rotation;
  Eigen::MatrixXd coefficients;  // K x F, first-order projections on the full quantised model
  Eigen::MatrixXd targets;       // 3m x F
  Eigen::MatrixXd translations;  // 3 moving x F
  std::optional<motion::ErrorMeter> meter;  // the original's global positions
  // Frame-major, per joint: the original's global rotations (compensation.cpp).
  std::vector<Eigen::Quaterniond> global_rotations;
  // Per joint: itself and its descendants, ascending; its index in layout.governed, or -1.
  std::vector<std::vector<int>> subtree;
  std::vector<int> governed_index;
  std::vector<motion::RotationOrder> rotation_orders;  // per joint
};

// What the rate search tries: a variant with k components, with residuals or not, and the
// finest pyramid levels it omits in every stream.
struct Candidate {
  PgaVariant variant = PgaVariant::kCoefficients;
  int k = 0;
  bool residuals = false;
  int dropped_levels = 0;
  // Each joint's residuals coded under its parent as decoded (compensation.cpp): the encoder's
  // choice, which the decoder does not see.
  bool compensated = false;
  bool operator==(const Candidate&) const = default;
};

// One segment's encoding: its parameters (model not yet placed in the header), its blocks with
// frame numbers of the clip, and what it cost.
struct SegmentEncoding {
  Params params;
  std::vector<EncodedBlock> blocks;
  motion::Clip decoded;
  std::size_t bytes = 0;  // blocks and segment header, plus the model's blob when it is its own
  std::size_t model_bytes = 0;  // that blob
  std::string variant;
  Candidate candidate;      // what the rate search chose
  double multiplier = 1.0;  // and its multiplier of the bound's steps
  // Every candidate the search sized: its multiplier and bytes (run_like starts from these).
  struct Tried {
    Candidate candidate;
    double multiplier = 1.0;
    std::size_t bytes = 0;
  };
  std::vector<Tried> tried;
};

// Compensation is tried under a tolerance at most this share of the lever (prepare_bound), and
// under one at most kCompensatedOnlyShare of it only the compensated coding is refined, when it
// searched smaller (docs/codec.md, Design decisions: Each joint coded under its decoded parent).
inline constexpr double kCompensatedToleranceShare = 0.05;
inline constexpr double kCompensatedOnlyShare = 0.005;

class Encoder {
 public:
  Encoder(const motion::Skeleton& skeleton, const motion::Clip& segment, const PgaOptions& options,
          const QuantisedPoseModel* fixed_model, std::uint32_t frame_offset)
      : source_{skeleton, segment, layout_of(skeleton), {}, {}, {}, {}, {}, std::nullopt, {}, {},
                {},       {}},
        options_(options),
        fixed_model_(fixed_model),
        frame_offset_(frame_offset) {}

  // `reference_spread`: under a distortion target, the RMS spread the target is relative to
  // (the whole clip's), so that segments meeting it make the clip meet it.
  Result<SegmentEncoding> run(const ErrorTarget& target, double reference_spread);
  // How run_like searches: like's candidates within `shortlist` times its best bytes, each
  // multiplier in quarter octaves about like's, then bisected `bisections` times.
  struct NearSearch {
    double shortlist = 3.0;
    int bisections = 3;
  };
  // The same with the candidates `like` tried (another encoder's run of the same segment), their
  // multipliers searched near like's only: how a stored model is tried (rate_search.cpp).
  Result<SegmentEncoding> run_like(const SegmentEncoding& like, const NearSearch& near,
                                   const ErrorTarget& target, double reference_spread);
  // Under a tolerance, `e` (from run) with its rotation steps raised axis by axis, then its
  // finest residual symbols chosen frame by frame, each kept when smaller and still meeting the
  // target. Done once per segment, on the encoding kept, since it costs more than the search.
  SegmentEncoding refined(SegmentEncoding e, const ErrorTarget& target) const;

 private:
  // prepare.cpp. `shell_distance`: the metric a tolerance holds (0: joint positions).
  Status prepare(double shell_distance);
  // The bound's steps for `tolerance` (rotation_step_, rotation_scalable_, min_position_step_).
  // `under_tolerance`: the target is a tolerance alone (compensation is tried only there).
  void prepare_bound(double tolerance, double shell_distance, bool under_tolerance);
  void classify_slots(double threshold);

  // rate_search.cpp. The segment prepared for `clip_target`, and the target its trials meet.
  Result<ErrorTarget> begin(const ErrorTarget& clip_target, double reference_spread);
  // The smallest encoding found so far.
  struct Chosen {
    std::optional<Params> params;
    std::optional<Candidate> candidate;
    double multiplier = 1.0;
    std::size_t bytes = std::numeric_limits<std::size_t>::max();
    std::vector<SegmentEncoding::Tried> tried;
  };
  // Candidate c at `multiplier` (none: its search found nothing) becomes `best` when it is
  // smaller and meets the target; true if it did.
  bool offer(const Candidate& c, std::optional<double> multiplier, const ErrorTarget& target,
             Chosen& best) const;
  // The final encoding of `best`.
  Result<SegmentEncoding> finish(const Chosen& best, const ErrorTarget& target) const;
  // The model truncated to c.k components, and the steps for `multiplier`.
  Params params_for(const Candidate& c, const ErrorTarget& target, double multiplier) const;
  // The largest multiplier (codec/multiplier_search.h) whose trial meets the target.
  std::optional<double> search(const Candidate& c, const ErrorTarget& target) const;
  // The same, searched near `seed` only (run_like), with `bisections`.
  std::optional<double> search_near(const Candidate& c, const ErrorTarget& target, double seed,
                                    int bisections) const;
  std::size_t model_bytes(int k) const {
    return fixed_model_ ? 0 : write_pose_model(base_.quantised.truncated(k)).size();
  }
  double rms_spread() const { return source_.meter->rms_spread(); }
  bool passes(const motion::ErrorStats& s, const ErrorTarget& t) const { return t.met_by(s); }

  // trial.cpp.
  Trial trial(const TrialRequest& request) const;

  // compensation.cpp (docs/codec.md, Design decisions: Each joint coded under its decoded
  // parent).
  // Joint j's residual on frame f about `base` (its base rotation there) that restores the
  // original's global rotation under `parent_global`, its parent as decoded.
  Eigen::Vector3d compensated_residual(int joint, std::size_t f, const Eigen::Quaterniond& base,
                                       const Eigen::Quaterniond& parent_global) const;
  // Joint j's decoded local rotation from `base` and its residual, as the decoder makes it.
  Eigen::Quaterniond with_residual(int joint, const Eigen::Quaterniond& base,
                                   const Eigen::Vector3d& residual) const;
  // Joint j's decoded local rotation without residuals (a joint that has none).
  Eigen::Quaterniond without_residual(int joint, const Eigen::Quaterniond& base) const;
  // Governed joint j's residuals of frames [first, first + n) coded at `steps` under its
  // parent's decoded global rotations: `base` and `parent_global` point at frame first's base
  // rotation and parent's, the next frames' `stride` further on. Fills `wanted` (the residuals
  // coded, 3 x n), `pyramid` and `recon` (as decoded); false when a symbol left int32.
  bool code_under_parent(int joint, std::size_t first, std::size_t n,
                         const Eigen::Quaterniond* base, const Eigen::Quaterniond* parent_global,
                         std::size_t stride, const std::vector<double>& steps, int dropped_levels,
                         Eigen::MatrixXd& wanted, math::QuantisedPyramid& pyramid,
                         Eigen::MatrixXd& recon) const;
  // The global rotations of `frames` frames of local rotations (frame-major, one per joint).
  void global_rotations(const Eigen::Quaterniond* local, std::size_t frames,
                        Eigen::Quaterniond* global) const;
  // The residuals of frames [first, first + n) coded joint by joint, parents first, each under
  // its parent as decoded; `decoded` holds those frames' base rotations. Fills `wanted` (the
  // residuals coded, 3 rows per governed joint), `residuals` (as decoded) and `pyramid` (every
  // governed joint's, as the stream lays them out). False when a symbol left int32.
  bool code_compensated_residuals(const Params& p, std::size_t first, std::size_t n,
                                  const motion::Clip& decoded, Eigen::MatrixXd& wanted,
                                  Eigen::MatrixXd& residuals,
                                  math::QuantisedPyramid& pyramid) const;

  // step_refinement.cpp. `e` refined as refined() says, coded as it is (with compensation or
  // without).
  SegmentEncoding refined_alone(SegmentEncoding e, const ErrorTarget& target) const;
  // Under a tolerance: raises the rotation steps one joint axis at a time while every frame stays
  // within.
  void refine_rotation_steps(Params& p, const ErrorTarget& target, bool compensated) const;

  // detail_choice.cpp. Under a tolerance: `e` with the residual symbols of the finest pyramid
  // levels moved towards 0 wherever every point of their frame stays within, when that is
  // smaller; otherwise `e`.
  SegmentEncoding choose_details(SegmentEncoding e, const ErrorTarget& target) const;
  // One frame f of those levels: `symbols` (rounded, 3 per governed joint), `prediction` and
  // `value` (in steps) as the pyramid gives them; `decoded` holds the frame's base rotations.
  void choose_frame_details(DetailChoice& choice, const std::vector<double>& steps, std::size_t f,
                            const Eigen::VectorXd& prediction,
                            Eigen::Ref<const Eigen::VectorXd> value, const motion::Clip& decoded,
                            std::span<std::int32_t> symbols) const;
  // The same under compensation, where a joint's exact value follows its parent's choice: the
  // symbols are rounded again from it, and chosen joint by joint, parents first, each try rounding
  // the joints below it again.
  void choose_compensated_frame(DetailChoice& choice, const std::vector<double>& steps,
                                std::size_t f, const Eigen::VectorXd& prediction,
                                const motion::Clip& decoded, std::span<std::int32_t> symbols) const;
  // The same for the root's orientation (its symbols at `step`), chosen before the residuals.
  void choose_root_details(DetailChoice& choice, double step, std::size_t f,
                           const Eigen::Quaterniond& prediction, const Eigen::Quaterniond& value,
                           std::span<std::int32_t> symbols) const;
  // And for the root's position (`prediction` and `value` in steps of `step`), chosen first.
  void choose_root_position_details(DetailChoice& choice, double step, std::size_t f,
                                    const Eigen::VectorXd& prediction,
                                    Eigen::Ref<const Eigen::VectorXd> value,
                                    std::span<std::int32_t> symbols) const;

  Source source_;
  PgaOptions options_;
  const QuantisedPoseModel* fixed_model_;
  std::uint32_t frame_offset_;
  Params base_;  // model (all components), slots, block size
  std::vector<double> reach_;
  // Per joint: the mean over frames of sum |p - joint|^2 over the points its rotation moves, and
  // the number of those points (the weights of d's squared error, for step allocation).
  std::vector<double> moment_;
  std::vector<int> moved_points_;
  ChannelSteps tolerance_steps_;
  // From the bound's steps, once per encode: per joint rotation step (radians, tangent form) and
  // whether the rate search scales it; the smallest position step.
  std::vector<double> rotation_step_;
  std::vector<bool> rotation_scalable_;
  double min_position_step_ = 0.0;
  // Whether the rate search tries each candidate with compensation too, and whether then the
  // compensated coding alone is refined (prepare_bound).
  bool tries_compensation_ = false;
  bool compensation_suffices_ = false;
  // The plans of the final encodings' modelled sections. A memo of its keys alone (the same
  // plans whoever asks first), so const trials may fill it.
  mutable SymbolPlans plans_;
};

}  // namespace mocarc::codec::pga
