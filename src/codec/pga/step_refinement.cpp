// The encoder's step refinement under a tolerance (pga/encoder.h, docs/codec.md, Rate control),
// then the detail choice on what it kept.
#include "codec/pga/encoder.h"

#include <algorithm>

#include "codec/pga/assembler.h"
#include "codec/pga/format.h"
#include "codec/pga/header.h"
#include "codec/pga/pyramid_symbols.h"
#include "math/pyramid.h"
#include "math/so3.h"
#include "motion/error_probe.h"

namespace mocarc::codec::pga {

namespace {

// Rounds of step raising under a tolerance (each raises a step by an octave at most).
constexpr int kMaxRefinementPasses = 32;

}  // namespace

// The bound's steps under one common multiplier leave slack: on most joints the actual error
// falls well short of the share the bound gave it, and a rotation about a bone's own axis
// moves the points below it less than one across it. Each rotation step (the root's, and each
// axis of every governed joint's residual) is raised in turns, by an octave, then by half as
// much after each miss down to an eighth of an octave, for as long as every frame stays within
// the tolerance and its axis still codes some non-zero symbol. A joint's decoded rotations
// depend on its own steps only (the residual pyramid codes each component alone), so each try
// re-quantises one joint and measures only the points below it (motion/error_probe.h). Under
// compensation the joints below it follow its decoded rotations, so a try re-codes its whole
// subtree, each joint under its parent's new rotations.
void Encoder::refine_rotation_steps(Params& p, const ErrorTarget& target, bool compensated) const {
  if (target.kind != ErrorTargetKind::kTolerance || !p.residuals) return;
  const Trial start = trial({.params = p, .keep_base = true, .compensated = compensated});
  if (!passes(start.stats, target)) return;
  const motion::Skeleton& skeleton = source_.skeleton;
  const motion::Clip& original = source_.clip;
  const SkeletonLayout& l = source_.layout;
  const std::size_t F = p.frame_count;
  const std::size_t J = skeleton.joint_count();
  motion::ErrorProbe probe(skeleton, *source_.meter, start.decoded);
  const bool root_subset =
      std::find(l.subset_joints.begin(), l.subset_joints.end(), 0) != l.subset_joints.end();
  std::vector<Eigen::Quaterniond> rotations(F);
  // Whether component c of a pyramid (every component when c < 0) has only zero symbols.
  auto silent = [](const math::QuantisedPyramid& q, int c) {
    auto zero = [&](const std::vector<std::int32_t>& symbols) {
      for (std::size_t i = 0; i < symbols.size(); ++i) {
        if (symbols[i] != 0 && (c < 0 || static_cast<int>(i) % q.dimension == c)) return false;
      }
      return true;
    };
    if (!zero(q.coarse_symbols)) return false;
    for (const auto& level : q.detail_symbols) {
      if (!zero(level)) return false;
    }
    return true;
  };
  // Set by the decode_ functions: whether the raised axis now codes only zeros (raising it
  // further saves nothing).
  bool raised_axis_silent = true;
  // The root's decoded rotations with its orientation pyramid at `step`.
  auto decode_root = [&](double step) {
    for (std::size_t first = 0; first < F; first += p.block_frames) {
      const std::size_t n = std::min<std::size_t>(p.block_frames, F - first);
      math::QuantisedPyramid q;
      std::vector<Eigen::Quaterniond> root;
      if (!math::encode_closed_loop(std::span(source_.root_rotation).subspan(first, n),
                                    unit_quantisation(n, step, p.dropped_levels), &q, &root)) {
        return false;
      }
      raised_axis_silent = raised_axis_silent && silent(q, -1);
      for (std::size_t i = 0; i < n; ++i) {
        rotations[first + i] =
            root_subset ? Assembler::expressible(skeleton.rotation_order(0), root[i]) : root[i];
      }
    }
    return true;
  };
  // Every governed joint's residuals about the base, as trial() computes them (without
  // compensation: with it they follow the parent's rotations and are computed on each try).
  Eigen::MatrixXd residuals(3 * l.governed.size(), compensated ? 0 : F);
  for (std::size_t f = 0; f < F && !compensated; ++f) {
    for (std::size_t g = 0; g < l.governed.size(); ++g) {
      const int j = l.governed[g];
      residuals.block<3, 1>(3 * g, f) =
          math::so3_log_at(start.base_rotations[f * J + j], original.frame_rotations(f)[j]);
    }
  }
  // Under compensation: every frame's decoded local and global rotations (frame-major, per
  // joint), as kept, and those of a try, which differ from them only in the tried subtree.
  std::vector<Eigen::Quaterniond> kept_local, kept_global, tried_local, tried_global;
  const std::vector<int>& governed_index = source_.governed_index;
  const std::vector<std::vector<int>>& subtree = source_.subtree;
  if (compensated) {
    kept_local = start.decoded.rotations;
    kept_global.resize(F * J);
    global_rotations(kept_local.data(), F, kept_global.data());
    tried_local = kept_local;
    tried_global = kept_global;
  }
  // The subtree of `joint` re-coded into tried_*, joint `joint` with residual steps `steps`
  // (the root: its rotations already in tried_local) and the others with theirs.
  Eigen::MatrixXd wanted, recon;
  std::vector<double> own(3);
  auto decode_subtree = [&](int joint, const std::vector<double>& steps, int axis) {
    for (const int d : subtree[joint]) {
      const int parent = skeleton.joints[d].parent;
      const int g = governed_index[d];
      if (g >= 0) std::copy_n(p.residual_steps.begin() + 3 * g, 3, own.begin());
      for (std::size_t first = 0; first < F && g >= 0; first += p.block_frames) {
        const std::size_t n = std::min<std::size_t>(p.block_frames, F - first);
        math::QuantisedPyramid q;
        if (!code_under_parent(d, first, n, start.base_rotations.data() + first * J + d,
                               tried_global.data() + first * J + parent, J,
                               d == joint ? steps : own, p.dropped_levels, wanted, q, recon)) {
          return false;
        }
        if (d == joint) raised_axis_silent = raised_axis_silent && silent(q, axis);
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t f = first + i;
          tried_local[f * J + d] = with_residual(d, start.base_rotations[f * J + d], recon.col(i));
        }
      }
      for (std::size_t f = 0; f < F; ++f) {
        tried_global[f * J + d] = parent < 0
                                      ? tried_local[f * J + d]
                                      : tried_global[f * J + parent] * tried_local[f * J + d];
      }
    }
    return true;
  };
  // A try's outcome: kept, or undone.
  auto settle = [&](int joint, bool keep) {
    for (const int d : subtree[joint]) {
      for (std::size_t f = 0; f < F; ++f) {
        if (keep) {
          kept_local[f * J + d] = tried_local[f * J + d];
          kept_global[f * J + d] = tried_global[f * J + d];
        } else {
          tried_local[f * J + d] = kept_local[f * J + d];
          tried_global[f * J + d] = kept_global[f * J + d];
        }
      }
    }
  };
  // Governed joint g's decoded rotations with its residual axes at `steps`.
  auto decode_joint = [&](std::size_t g, const std::vector<double>& steps, int axis) {
    const int joint = l.governed[g];
    for (std::size_t first = 0; first < F; first += p.block_frames) {
      const std::size_t n = std::min<std::size_t>(p.block_frames, F - first);
      math::QuantisedPyramid q;
      Eigen::MatrixXd recon;
      if (!math::encode_closed_loop(normalised(residuals.block(3 * g, first, 3, n), steps),
                                    unit_quantisation(n, 1.0, p.dropped_levels), &q, &recon)) {
        return false;
      }
      raised_axis_silent = raised_axis_silent && silent(q, axis);
      denormalise(recon, steps);
      for (std::size_t i = 0; i < n; ++i) {
        rotations[first + i] =
            with_residual(joint, start.base_rotations[(first + i) * J + joint], recon.col(i));
      }
    }
    return true;
  };
  // Tunable -1 is the root's orientation step; tunable 3g + a is axis a of governed joint g.
  std::vector<int> tunables;
  if (skeleton.rotation_order(0).count > 0) tunables.push_back(-1);
  for (std::size_t g = 0; g < l.governed.size(); ++g) {
    if (!rotation_scalable_[l.governed[g]]) continue;
    for (int a = 0; a < 3; ++a) tunables.push_back(static_cast<int>(3 * g) + a);
  }
  // Raises of an octave first, then halved on each miss down to an eighth of an octave. When
  // every step has missed, each one not yet silent gets one more round of eighths: the others'
  // raises since its last miss moved where the errors are.
  std::vector<int> raise(tunables.size(), 8);
  std::vector<bool> silent_axis(tunables.size(), false);
  bool last_round = false;
  std::vector<double> steps(3);
  for (int pass = 0; pass < kMaxRefinementPasses; ++pass) {
    bool tried = false;
    for (std::size_t t = 0; t < tunables.size(); ++t) {
      if (raise[t] == 0) continue;
      tried = true;
      const int u = tunables[t];
      bool within = false;
      raised_axis_silent = true;
      const int joint = u < 0 ? 0 : l.governed[static_cast<std::size_t>(u) / 3];
      if (u < 0) {
        const double step = stored(p.root_rotation_step * eighth_octaves(raise[t]));
        if (compensated) {
          within = decode_root(step);
          for (std::size_t f = 0; f < F && within; ++f) tried_local[f * J] = rotations[f];
          within = within && decode_subtree(0, steps, -1) &&
                   probe.within_subtree(0, tried_local, target.value);
        } else {
          within = decode_root(step) && probe.within(0, rotations, target.value);
        }
        if (within) p.root_rotation_step = step;
      } else {
        const std::size_t g = static_cast<std::size_t>(u) / 3;
        const int exponent = p.residual_exponents[u] + raise[t];
        if (exponent <= static_cast<int>(kMaxResidualExponent)) {
          for (int a = 0; a < 3; ++a) steps[a] = p.residual_steps[3 * g + a];
          steps[u % 3] = residual_step(p.residual_base, exponent);
          if (compensated) {
            within = decode_subtree(joint, steps, u % 3) &&
                     probe.within_subtree(joint, tried_local, target.value);
          } else {
            within = decode_joint(g, steps, u % 3) && probe.within(joint, rotations, target.value);
          }
          if (within) {
            p.residual_exponents[u] = exponent;
            p.residual_steps[u] = steps[u % 3];
          }
        }
      }
      if (compensated) settle(joint, within);
      if (within) {
        if (compensated) {
          probe.set_subtree(joint, kept_local);
        } else {
          probe.set(joint, rotations);
        }
        if (raised_axis_silent) {
          raise[t] = 0;
          silent_axis[t] = true;
        }
      } else {
        raise[t] /= 2;
      }
    }
    if (!tried) {
      if (last_round) break;
      last_round = true;
      for (std::size_t t = 0; t < tunables.size(); ++t) raise[t] = silent_axis[t] ? 0 : 1;
    }
  }
}

SegmentEncoding Encoder::refined(SegmentEncoding e, const ErrorTarget& target) const {
  if (target.kind != ErrorTargetKind::kTolerance) return e;
  SegmentEncoding kept = refined_alone(std::move(e), target);
  // The same candidate coded the other way (with compensation or without), as the search sized
  // it, is refined too, and the smaller kept: the refinement and the detail choice gain more on
  // one or the other than the search's sizes tell. Under the tightest tolerances compensation won
  // so nearly always that a compensated winner stands alone (docs/codec.md, Design decisions:
  // Each joint coded under its decoded parent).
  if (kept.candidate.compensated && compensation_suffices_) return kept;
  Candidate other = kept.candidate;
  other.compensated = !other.compensated;
  const auto sized =
      std::find_if(kept.tried.begin(), kept.tried.end(),
                   [&](const SegmentEncoding::Tried& t) { return t.candidate == other; });
  if (sized == kept.tried.end()) return kept;
  Chosen alternative;
  alternative.multiplier = sized->multiplier;
  alternative.params = params_for(other, target, alternative.multiplier);
  alternative.candidate = other;
  alternative.tried = kept.tried;
  Result<SegmentEncoding> start = finish(alternative, target);
  if (!start) return kept;
  SegmentEncoding refined_other = refined_alone(std::move(*start), target);
  if (refined_other.bytes < kept.bytes) return refined_other;
  return kept;
}

SegmentEncoding Encoder::refined_alone(SegmentEncoding e, const ErrorTarget& target) const {
  if (options_.refine_steps) {
    Params p = e.params;
    refine_rotation_steps(p, target, e.candidate.compensated);
    Trial t = trial({.params = p,
                     .zstd_level = options_.zstd_level,
                     .want_blocks = true,
                     .compensated = e.candidate.compensated});
    // The probe measures as the meter does; should the two still disagree, `e` stands.
    const std::size_t bytes = t.bytes + segment_bytes(p) + e.model_bytes;
    if (passes(t.stats, target) && bytes < e.bytes) {
      p.model_index = e.params.model_index;
      e.params = std::move(p);
      e.blocks = std::move(t.blocks);
      e.decoded = std::move(t.decoded);
      e.bytes = bytes;
    }
  }
  return choose_details(std::move(e), target);
}

}  // namespace mocarc::codec::pga
