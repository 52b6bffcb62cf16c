// The encoder's rate search (pga/encoder.h, docs/codec.md, Rate control): the candidates, each
// with the largest step multiplier that meets the target, and the smallest encoding of them.
#include "codec/pga/encoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "codec/multiplier_search.h"
#include "codec/pga/header.h"
#include "codec/step_allocation.h"

namespace mocarc::codec::pga {

namespace {

// "k=3 -2 levels", "k=0 +residuals", "ik k=8": the coefficients variant is the one unnamed (every
// clip row and segment row holds this text).
std::string describe_variant(const Params& p) {
  return std::string(p.variant == PgaVariant::kIk ? "ik " : "") + "k=" + std::to_string(p.k()) +
         (p.residuals ? " +residuals" : "") +
         (p.dropped_levels > 0 ? " -" + std::to_string(p.dropped_levels) + " levels" : "");
}

}  // namespace

Params Encoder::params_for(const Candidate& c, const ErrorTarget& target, double multiplier) const {
  Params p = base_;
  p.variant = c.variant;
  p.dropped_levels = c.dropped_levels;
  const int n = static_cast<int>(source_.layout.governed.size());
  set_model(p, base_.quantised.truncated(c.k), source_.layout.governed);
  const double root_reach = std::max(reach_.empty() ? 1.0 : reach_[0], 1e-9);
  if (target.kind == ErrorTargetKind::kDistortion && c.residuals) {
    // d is a mean squared error: uniform quantisation noise of step s at joint a adds about
    // s^2 moment(a) to it, so steps s_a ~ 1 / sqrt(moment(a)) spend bits where d feels them
    // (reverse water-filling); root position noise reaches every point.
    const double e = std::max(target.value / 100.0 * rms_spread(), 1e-9) * multiplier;
    const double points = std::max(1, source_.meter->point_count());
    auto rotation_step = [&](int j) {
      return moment_[j] > 0 ? e * std::sqrt(points / moment_[j])
                            : kFreeRotationStepDeg * std::numbers::pi / 180.0;
    };
    p.root_position_step = e;
    p.root_rotation_step = rotation_step(0);
    p.translation_step = e;
    p.target_step = e;
    p.residuals = n > 0;
    std::vector<double> joint_steps;
    for (int j : source_.layout.governed) joint_steps.push_back(rotation_step(j));
    snap_residual_steps(p, joint_steps);
    double smallest = std::numeric_limits<double>::infinity();
    for (double step : joint_steps) smallest = std::min(smallest, step);
    p.coefficient_step = std::isfinite(smallest) ? 4.0 * smallest : p.root_rotation_step;
  } else if (target.kind == ErrorTargetKind::kDistortion) {
    // d is an RMS error relative to the motion's RMS spread: steps start at that error.
    const double e = std::max(target.value / 100.0 * rms_spread(), 1e-9) * multiplier;
    p.root_position_step = e;
    p.root_rotation_step = e / root_reach;
    p.coefficient_step = e / root_reach;
    p.target_step = e;
    p.translation_step = e;
    p.residuals = false;
    set_residual_grid(p, 1.0, {});
  } else {
    // A tolerance: the reference codec's bound (step_allocation.h) in tangent form, computed
    // once per encode by prepare_bound.
    const motion::Skeleton& s = source_.skeleton;
    p.root_position_step = min_position_step_ * multiplier;
    p.root_rotation_step =
        (s.rotation_order(0).count > 0 ? rotation_step_[0] : target.value / root_reach) *
        multiplier;
    p.translation_step = min_position_step_ * multiplier;
    p.residuals = n > 0;
    std::vector<double> joint_steps;
    double smallest = std::numeric_limits<double>::infinity();
    for (int j : source_.layout.governed) {
      joint_steps.push_back(rotation_scalable_[j] ? rotation_step_[j] * multiplier
                                                  : rotation_step_[j]);
      smallest = std::min(smallest, joint_steps.back());
    }
    snap_residual_steps(p, joint_steps);
    // The base only predicts; residuals carry the precision. A coarse base costs little.
    p.coefficient_step = std::isfinite(smallest) ? 4.0 * smallest : p.root_rotation_step;
    p.target_step = 4.0 * p.root_position_step;
  }
  for (double* s : {&p.root_position_step, &p.root_rotation_step, &p.coefficient_step,
                    &p.target_step, &p.translation_step}) {
    *s = stored(*s);
  }
  return p;
}

// Multipliers 2^-19 to 2^11 of the bound's steps, then 6 bisections.
constexpr MultiplierSchedule kRateSearch{11, 19, 6, true};
// The compensated candidate's multiplier: near the best's, then this many bisections.
constexpr int kCompensatedBisections = 3;

std::optional<double> Encoder::search(const Candidate& c, const ErrorTarget& target) const {
  return search_multiplier(kRateSearch, [&](double m) {
    return passes(trial({.params = params_for(c, target, m), .compensated = c.compensated}).stats,
                  target);
  });
}

Result<ErrorTarget> Encoder::begin(const ErrorTarget& clip_target, double reference_spread) {
  MOCARC_RETURN_IF_ERROR(clip_target.validate());
  // The shell matters only where a tolerance holds on every frame.
  const double shell = clip_target.frame_tolerance() > 0.0 ? clip_target.shell_distance : 0.0;
  MOCARC_RETURN_IF_ERROR(prepare(shell));
  ErrorTarget target = clip_target;
  if (target.kind == ErrorTargetKind::kDistortion && rms_spread() > 0 && reference_spread > 0)
    target.value *= reference_spread / rms_spread();
  // The bound's steps: for a distortion target, for the tolerance of an error as large as d
  // allows on average (the rate search scales them).
  // With both targets, from the smaller tolerance.
  double tolerance = target.kind == ErrorTargetKind::kTolerance
                         ? target.value
                         : std::max(target.value / 100.0 * rms_spread(), 1e-9);
  if (target.tolerance_cap > 0.0) tolerance = std::min(tolerance, target.tolerance_cap);
  prepare_bound(tolerance, shell, target.kind == ErrorTargetKind::kTolerance);
  classify_slots(0.01 * tolerance);
  return target;
}

bool Encoder::offer(const Candidate& c, std::optional<double> multiplier, const ErrorTarget& target,
                    Chosen& best) const {
  if (!multiplier) return false;
  const Params p = params_for(c, target, *multiplier);
  const Trial sized =
      trial({.params = p, .zstd_level = options_.search_zstd_level, .compensated = c.compensated});
  const std::size_t bytes = sized.bytes + segment_bytes(p) + model_bytes(c.k);
  if (!passes(sized.stats, target)) return false;
  best.tried.push_back({c, *multiplier, bytes});
  if (bytes >= best.bytes) return false;
  best.params = p;
  best.candidate = c;
  best.multiplier = *multiplier;
  best.bytes = bytes;
  return true;
}

Result<SegmentEncoding> Encoder::finish(const Chosen& best, const ErrorTarget& target) const {
  if (!best.params) {
    return make_error(ErrorCode::kToleranceMissed, "pga: no setting meets " + target.describe());
  }
  Trial final_trial = trial({.params = *best.params,
                             .zstd_level = options_.zstd_level,
                             .want_blocks = true,
                             .compensated = best.candidate->compensated});
  if (!passes(final_trial.stats, target)) {
    return make_error(ErrorCode::kToleranceMissed,
                      "pga: the final encoding misses " + target.describe());
  }
  SegmentEncoding out;
  out.params = *best.params;
  out.candidate = *best.candidate;
  out.multiplier = best.multiplier;
  out.tried = best.tried;
  out.blocks = std::move(final_trial.blocks);
  out.decoded = std::move(final_trial.decoded);
  out.model_bytes = model_bytes(best.params->k());
  out.bytes = final_trial.bytes + segment_bytes(*best.params) + out.model_bytes;
  out.variant = describe_variant(*best.params);
  return out;
}

Result<SegmentEncoding> Encoder::run(const ErrorTarget& clip_target, double reference_spread) {
  auto prepared = begin(clip_target, reference_spread);
  if (!prepared) return prepared.error();
  const ErrorTarget& target = *prepared;
  // Candidates: (variant, k, residuals). A tolerance needs residuals; a distortion target tries
  // the model alone at each k, and with residuals where the model alone falls short.
  const int K = base_.k();
  std::vector<int> ks;
  const std::vector<int>& wanted = target.kind == ErrorTargetKind::kTolerance
                                       ? options_.tolerance_components
                                       : options_.candidate_components;
  for (int k : wanted) {
    if (k <= K && std::find(ks.begin(), ks.end(), k) == ks.end()) ks.push_back(k);
  }
  if (ks.empty()) ks.push_back(K);
  std::vector<PgaVariant> variants;
  if (options_.forced_variant) {
    variants.push_back(*options_.forced_variant);
  } else {
    variants.push_back(PgaVariant::kCoefficients);
    if (options_.try_ik) variants.push_back(PgaVariant::kIk);
  }
  std::vector<Candidate> candidates;
  for (PgaVariant v : variants) {
    for (int k : ks) candidates.push_back({v, k, target.kind == ErrorTargetKind::kTolerance, 0});
    if (target.kind == ErrorTargetKind::kDistortion) {
      candidates.push_back({v, 0, true, 0});
      if (K > 0) candidates.push_back({v, std::min(K, 8), true, 0});
    }
  }
  Chosen best;
  for (const Candidate& c : candidates) {
    if (c.variant == PgaVariant::kIk && c.k == 0) continue;
    offer(c, search(c, target), target, best);
  }
  // Under a tight tolerance, the best coded again with each joint under its decoded parent, its
  // multiplier searched near the best's (docs/codec.md, Design decisions: Each joint coded under
  // its decoded parent); refined() refines both.
  if (best.candidate && tries_compensation_) {
    Candidate c = *best.candidate;
    c.compensated = true;
    offer(c, search_near(c, target, best.multiplier, kCompensatedBisections), target, best);
  }
  // Under a distortion target, the paper omits the finest levels of detail: try dropping 1, 2,
  // 3 levels of the best candidate while that keeps shrinking it (a tolerance bounds every
  // frame, which interpolated samples cannot promise, so it keeps all levels).
  if (best.candidate && target.kind == ErrorTargetKind::kDistortion) {
    for (int dropped = 1; dropped <= options_.max_dropped_levels; ++dropped) {
      Candidate c = *best.candidate;
      c.dropped_levels = dropped;
      if (!offer(c, search(c, target), target, best)) break;
    }
  }
  return finish(best, target);
}

// A stored model's encoding is searched only near the choices of the segment's own (docs/codec.md,
// Design decisions: Offered models): the candidates that came within a shortlist of its best,
// each multiplier in quarter octaves either way from its own, then a few bisections.
constexpr double kNearStep = 1.189207115002721;  // 2^(1/4)
constexpr int kNearSteps = 4;                    // an octave either way
constexpr int kNearStepsDown = 8;

std::optional<double> Encoder::search_near(const Candidate& c, const ErrorTarget& target,
                                           double seed, int bisections) const {
  // search_multiplier's doublings and halvings are quarter octaves about the seed here.
  const auto near = [seed](double x) { return seed * std::pow(kNearStep, std::log2(x)); };
  const MultiplierSchedule schedule{kNearSteps, kNearStepsDown, bisections, true};
  const auto found = search_multiplier(schedule, [&](double x) {
    return passes(
        trial({.params = params_for(c, target, near(x)), .compensated = c.compensated}).stats,
        target);
  });
  if (!found) return std::nullopt;
  return near(*found);
}

Result<SegmentEncoding> Encoder::run_like(const SegmentEncoding& like, const NearSearch& near,
                                          const ErrorTarget& clip_target, double reference_spread) {
  auto prepared = begin(clip_target, reference_spread);
  if (!prepared) return prepared.error();
  const ErrorTarget& target = *prepared;
  std::size_t least = std::numeric_limits<std::size_t>::max();
  for (const auto& t : like.tried) least = std::min(least, t.bytes);
  // The multiplier like found for a candidate, or nothing.
  const auto seed_of = [&](const Candidate& c) -> std::optional<double> {
    for (const auto& t : like.tried) {
      if (t.candidate == c) return t.multiplier;
    }
    return std::nullopt;
  };
  Chosen best;
  std::vector<Candidate> done;
  for (const auto& t : like.tried) {
    if (t.candidate.dropped_levels > 0 ||
        static_cast<double>(t.bytes) > near.shortlist * static_cast<double>(least))
      continue;
    Candidate c = t.candidate;
    if (c.compensated && !tries_compensation_) continue;
    c.k = std::min(c.k, base_.k());
    if (c.variant == PgaVariant::kIk && c.k == 0) continue;
    // Two of like's candidates can be one here, where k is clamped to this model's.
    if (std::find(done.begin(), done.end(), c) != done.end()) continue;
    done.push_back(c);
    offer(c, search_near(c, target, t.multiplier, near.bisections), target, best);
  }
  // As run() does, the finest levels dropped while that shrinks it.
  if (best.candidate && target.kind == ErrorTargetKind::kDistortion) {
    for (int dropped = 1; dropped <= options_.max_dropped_levels; ++dropped) {
      Candidate c = *best.candidate;
      c.dropped_levels = dropped;
      const double seed = seed_of(c).value_or(best.multiplier);
      if (!offer(c, search_near(c, target, seed, near.bisections), target, best)) break;
    }
  }
  return finish(best, target);
}

}  // namespace mocarc::codec::pga
