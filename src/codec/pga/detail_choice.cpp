// The encoder's detail choice (pga/detail_choice.h, docs/codec.md, Rate control; Design
// decisions: Four detail levels chosen per frame, in rounds).
#include "codec/pga/encoder.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "codec/pga/assembler.h"
#include "codec/pga/detail_choice.h"
#include "codec/pga/header.h"
#include "math/so3.h"

namespace mocarc::codec::pga {

namespace {

// What the detail choice tries on three symbols `v` (a joint's rotation or the root's
// position), keeping a move where the frame stays within.
enum class ZeroMove {
  kAll,           // all three to 0 at once
  kAxisOrNearer,  // each axis to 0, or else one step nearer 0, smallest symbol first
};

// `fits(w)` says whether symbols w keep the frame within; `keep(w)` makes them the probe's.
// Returns whether a move was kept.
template <typename Fits, typename Keep>
bool move_towards_zero(ZeroMove move, std::int32_t* v, const Fits& fits, const Keep& keep) {
  if (v[0] == 0 && v[1] == 0 && v[2] == 0) return false;
  if (move == ZeroMove::kAll) {
    const std::int32_t none[3] = {0, 0, 0};
    if (!fits(none)) return false;
    keep(none);
    v[0] = v[1] = v[2] = 0;
    return true;
  }
  bool moved = false;
  int axes[3] = {0, 1, 2};
  std::sort(axes, axes + 3, [&](int a, int b) { return std::abs(v[a]) < std::abs(v[b]); });
  for (int a : axes) {
    if (v[a] == 0) continue;
    const std::int32_t nearer = v[a] > 0 ? v[a] - 1 : v[a] + 1;
    for (const std::int32_t candidate : {std::int32_t{0}, nearer}) {
      if (candidate != 0 && nearer == 0) break;
      std::int32_t w[3] = {v[0], v[1], v[2]};
      w[a] = candidate;
      if (fits(w)) {
        keep(w);
        v[a] = candidate;
        moved = true;
        break;
      }
    }
  }
  return moved;
}

// At most `rounds` rounds of both moves over sets 0..count-1 in that order, until a round keeps
// none; `move(m, i)` makes move m on set i and returns whether it kept it. A move often lowers
// the frame's error (the rounded symbols are each nearest their value, not jointly best), which
// makes room for moves that failed before: on four CMU clips at 1 cm, 8 rounds at most took 14%
// off the bytes of a single one.
template <typename Move>
void zero_rounds(int rounds, std::size_t count, const Move& move) {
  for (int round = 0; round < rounds; ++round) {
    bool moved = false;
    for (const ZeroMove m : {ZeroMove::kAll, ZeroMove::kAxisOrNearer}) {
      for (std::size_t i = 0; i < count; ++i) moved = move(m, i) || moved;
    }
    if (!moved) return;
  }
}

// The rotation form: `rotation_with(w)` is joint's rotation with symbols w.
template <typename RotationWith>
bool move_rotation_towards_zero(ZeroMove move, motion::ErrorProbe& probe, int joint, std::size_t f,
                                double limit, std::int32_t* v, const RotationWith& rotation_with) {
  return move_towards_zero(
      move, v,
      [&](const std::int32_t* w) { return probe.frame_within(joint, f, rotation_with(w), limit); },
      [&](const std::int32_t* w) { probe.set_frame(joint, f, rotation_with(w)); });
}

// Where the frame misses `limit` (its error `error`), moves the symbol of v[0..count) that lowers
// the error most to its other neighbour of its exact value (`exact(i)`, in steps), one at a time
// and at most `rounds` times. Symbols come in groups of three (a joint's rotation, the root's
// position): `error_with(i, w)` is the frame's error with w in place of symbol i's group, and
// `keep(i)` makes the group's symbols the probe's. Returns the error left.
template <typename Exact, typename ErrorWith, typename Keep>
double repair(std::int32_t* v, std::size_t count, std::size_t rounds, const Exact& exact,
              double error, double limit, const ErrorWith& error_with, const Keep& keep) {
  for (std::size_t round = 0; error > limit && round < rounds; ++round) {
    std::size_t best = count;
    std::int32_t best_symbol = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const std::int32_t* group = v + i / 3 * 3;
      std::int32_t w[3] = {group[0], group[1], group[2]};
      const bool up = exact(i) > w[i % 3];
      // A symbol at int32's end has no neighbour past it.
      if (w[i % 3] == (up ? std::numeric_limits<std::int32_t>::max()
                          : std::numeric_limits<std::int32_t>::min())) {
        continue;
      }
      w[i % 3] += up ? 1 : -1;
      if (const double e = error_with(i, w); e < error) {
        error = e;
        best = i;
        best_symbol = w[i % 3];
      }
    }
    if (best == count) break;
    v[best] = best_symbol;
    keep(best);
  }
  return error;
}

}  // namespace

SegmentEncoding Encoder::choose_details(SegmentEncoding e, const ErrorTarget& target) const {
  if (target.kind != ErrorTargetKind::kTolerance || !e.params.residuals ||
      options_.chosen_detail_levels <= 0) {
    return e;
  }
  // Rounds of moves on the finest `levels` first, the root's allowed past the tolerance by
  // kRootSlack. A frame they leave past the tolerance, which the residuals' repair could not
  // bring back, fails the meter's measure: the choice is then made again on one level fewer
  // with the root held to the tolerance, then in a single round, each staying closer to the
  // rounded symbols. Should the meter still disagree, `e` stands.
  // Then, before giving up, the same with the choice held a little inside the tolerance: the
  // coarser levels' choices then leave the finer levels room to round within it.
  struct Try {
    int levels, rounds;
    double root_slack, inside;
  };
  const int levels = options_.chosen_detail_levels;
  const int fewer = std::max(levels - 1, 1);
  const int rounds = options_.detail_choice_rounds;  // validated: at least 1
  const Try tries[] = {{levels, rounds, kRootSlack, 1.0},
                       {fewer, rounds, 1.0, 1.0},
                       {levels, rounds, 1.0, 0.97},
                       {fewer, rounds, 1.0, 0.94},
                       {fewer, 1, 1.0, 1.0}};
  for (const Try& t : tries) {
    DetailChoice choice{motion::ErrorProbe(source_.skeleton, *source_.meter, e.decoded),
                        target.value * t.inside,
                        t.levels,
                        t.rounds,
                        t.root_slack,
                        false,
                        {},
                        {},
                        {}};
    Trial chosen = trial({.params = e.params,
                          .zstd_level = options_.zstd_level,
                          .want_blocks = true,
                          .detail = &choice,
                          .compensated = e.candidate.compensated});
    if (!passes(chosen.stats, target)) continue;
    const std::size_t bytes = chosen.bytes + segment_bytes(e.params) + e.model_bytes;
    if (bytes >= e.bytes) return e;
    e.blocks = std::move(chosen.blocks);
    e.decoded = std::move(chosen.decoded);
    e.bytes = bytes;
    return e;
  }
  return e;
}

void Encoder::choose_root_position_details(DetailChoice& choice, double step, std::size_t f,
                                           const Eigen::VectorXd& prediction,
                                           Eigen::Ref<const Eigen::VectorXd> value,
                                           std::span<std::int32_t> symbols) const {
  motion::ErrorProbe& probe = choice.probe;
  const double limit = choice.tolerance * choice.root_slack;
  std::int32_t* v = symbols.data();
  // The root's position with symbols w, as the pyramid and trial() assemble it.
  auto position_with = [&](const std::int32_t* w) {
    return Eigen::Vector3d((prediction[0] + w[0] * 1.0) * step, (prediction[1] + w[1] * 1.0) * step,
                           (prediction[2] + w[2] * 1.0) * step);
  };
  auto error_with = [&](const std::int32_t* w) {
    return probe.frame_error_with_translation(0, f, position_with(w));
  };
  auto keep = [&](const std::int32_t* w) { probe.set_frame_translation(0, f, position_with(w)); };
  const double error = probe.set_frame_translation(0, f, position_with(v));
  const Eigen::Vector3d exact = value.head<3>() - prediction.head<3>();
  repair(
      v, 3, 3, [&](std::size_t i) { return exact[static_cast<Eigen::Index>(i)]; }, error, limit,
      [&](std::size_t, const std::int32_t* w) { return error_with(w); },
      [&](std::size_t) { keep(v); });
  zero_rounds(choice.rounds, 1, [&](ZeroMove move, std::size_t) {
    return move_towards_zero(
        move, v, [&](const std::int32_t* w) { return error_with(w) <= limit; }, keep);
  });
}

void Encoder::choose_root_details(DetailChoice& choice, double step, std::size_t f,
                                  const Eigen::Quaterniond& prediction,
                                  const Eigen::Quaterniond& value,
                                  std::span<std::int32_t> symbols) const {
  const motion::RotationOrder order = source_.skeleton.rotation_order(0);
  const bool subset = order.count == 1 || order.count == 2;
  // The root's rotation with symbols v, as the pyramid and trial() assemble it.
  auto rotation_with = [&](const std::int32_t* v) {
    const Eigen::Vector3d applied(v[0] * step, v[1] * step, v[2] * step);
    const Eigen::Quaterniond q = (prediction * math::so3_exp(applied)).normalized();
    return subset ? Assembler::expressible(order, q) : q;
  };
  motion::ErrorProbe& probe = choice.probe;
  const double limit = choice.tolerance * choice.root_slack;
  std::int32_t* v = symbols.data();
  const int root[1] = {0};
  const Eigen::Quaterniond rounded = rotation_with(v);
  const double error = probe.set_frame_rotations(f, root, std::span(&rounded, 1));
  // As for the residuals: where the frame as rounded misses, the axis that helps most moves to
  // its other neighbour of the exact value.
  const Eigen::Vector3d exact = math::so3_log(prediction.conjugate() * value) / step;
  repair(
      v, 3, 3, [&](std::size_t i) { return exact[static_cast<Eigen::Index>(i)]; }, error, limit,
      [&](std::size_t, const std::int32_t* w) { return probe.frame_error(0, f, rotation_with(w)); },
      [&](std::size_t) { probe.set_frame(0, f, rotation_with(v)); });
  zero_rounds(choice.rounds, 1, [&](ZeroMove move, std::size_t) {
    return move_rotation_towards_zero(move, probe, 0, f, limit, v, rotation_with);
  });
}

void Encoder::choose_frame_details(DetailChoice& choice, const std::vector<double>& steps,
                                   std::size_t f, const Eigen::VectorXd& prediction,
                                   Eigen::Ref<const Eigen::VectorXd> value,
                                   const motion::Clip& decoded,
                                   std::span<std::int32_t> symbols) const {
  const std::vector<int>& governed = source_.layout.governed;
  const Eigen::Quaterniond* base = decoded.frame_rotations(f);
  // Joint j's rotation with residual symbols v, as trial() assembles it.
  auto rotation_with = [&](std::size_t g, const std::int32_t* v) {
    Eigen::Vector3d r;
    for (int a = 0; a < 3; ++a) {
      const std::size_t c = 3 * g + a;
      r[a] = (prediction[static_cast<Eigen::Index>(c)] + v[a] * 1.0) * steps[c];
    }
    const int j = governed[g];
    return with_residual(j, base[j], r);
  };
  motion::ErrorProbe& probe = choice.probe;
  const double limit = choice.tolerance;
  // The frame as rounded. Choices on coarser levels moved its prediction, so the probe learns
  // it, and where it now misses the limit the symbol that helps most moves to its other
  // neighbour of the exact value, one at a time.
  choice.rotations.resize(governed.size());
  for (std::size_t g = 0; g < governed.size(); ++g)
    choice.rotations[g] = rotation_with(g, symbols.data() + 3 * g);
  double error = probe.set_frame_rotations(f, governed, choice.rotations);
  error = repair(
      symbols.data(), symbols.size(), symbols.size(),
      [&](std::size_t c) {
        return value[static_cast<Eigen::Index>(c)] - prediction[static_cast<Eigen::Index>(c)];
      },
      error, limit,
      [&](std::size_t c, const std::int32_t* w) {
        return probe.frame_error(governed[c / 3], f, rotation_with(c / 3, w));
      },
      [&](std::size_t c) {
        const std::size_t g = c / 3;
        probe.set_frame(governed[g], f, rotation_with(g, symbols.data() + 3 * g));
      });
  // Leaves first: a joint near the end of a chain moves the fewest points.
  zero_rounds(choice.rounds, governed.size(), [&](ZeroMove move, std::size_t i) {
    const std::size_t g = governed.size() - 1 - i;
    return move_rotation_towards_zero(move, probe, governed[g], f, limit, symbols.data() + 3 * g,
                                      [&](const std::int32_t* w) { return rotation_with(g, w); });
  });
  // A frame the repair and the moves left past the tolerance fails the meter's measure: the
  // trial stops here.
  if (error > limit && probe.frame_max_err(f) > limit) choice.missed = true;
}

void Encoder::choose_compensated_frame(DetailChoice& choice, const std::vector<double>& steps,
                                       std::size_t f, const Eigen::VectorXd& prediction,
                                       const motion::Clip& decoded,
                                       std::span<std::int32_t> symbols) const {
  const motion::Skeleton& skeleton = source_.skeleton;
  const std::vector<int>& governed = source_.layout.governed;
  const std::vector<int>& governed_index = source_.governed_index;
  const int J = skeleton.joint_count();
  const Eigen::Quaterniond* base = decoded.frame_rotations(f);
  motion::ErrorProbe& probe = choice.probe;
  const double limit = choice.tolerance;
  using State = DetailChoice::FrameState;
  State& kept = choice.kept;
  State& tried = choice.tried;
  // Joint d's rotations in `s` from its symbols there (its base when it has none).
  auto place = [&](State& s, int d) {
    const int g = governed_index[d];
    if (g >= 0) {
      Eigen::Vector3d r;
      for (int a = 0; a < 3; ++a) {
        const std::size_t c = 3 * static_cast<std::size_t>(g) + a;
        r[a] = (prediction[static_cast<Eigen::Index>(c)] + s.symbols[c] * 1.0) * steps[c];
      }
      s.local[d] = with_residual(d, base[d], r);
    } else {
      s.local[d] = without_residual(d, base[d]);
    }
    const int parent = skeleton.joints[d].parent;
    s.global[d] = parent < 0 ? s.local[d] : s.global[parent] * s.local[d];
  };
  // Symbol c's exact value (in steps, less the prediction) under its joint's parent in `s`.
  auto exact = [&](const State& s, std::size_t c) {
    const int d = governed[c / 3];
    const Eigen::Vector3d r =
        compensated_residual(d, f, base[d], s.global[skeleton.joints[d].parent]);
    return r[static_cast<Eigen::Index>(c % 3)] / steps[c] -
           prediction[static_cast<Eigen::Index>(c)];
  };
  // Joint d's symbols in `s` rounded from its exact value, as the pyramid rounds; false where
  // one leaves int32.
  auto round_joint = [&](State& s, int d) {
    const std::size_t first = 3 * static_cast<std::size_t>(governed_index[d]);
    for (std::size_t c = first; c < first + 3; ++c) {
      const double q = std::round(exact(s, c));
      if (!(std::abs(q) <= static_cast<double>(std::numeric_limits<std::int32_t>::max())))
        return false;
      s.symbols[c] = static_cast<std::int32_t>(q);
    }
    return true;
  };
  // Joint j with symbols w in `tried`, the governed joints below rounded again under it; false
  // where that leaves int32 (the try is refused).
  auto set_tried = [&](int j, const std::int32_t* w) {
    tried.local = kept.local;
    tried.global = kept.global;
    tried.symbols = kept.symbols;
    std::copy_n(w, 3, tried.symbols.begin() + 3 * governed_index[j]);
    for (int d : source_.subtree[j]) {
      if (d != j && governed_index[d] >= 0 && !round_joint(tried, d)) return false;
      place(tried, d);
    }
    return true;
  };
  // Copied, not swapped: repair() holds a pointer into kept.symbols.
  auto keep = [&](int j, const std::int32_t* w) {
    set_tried(j, w);
    kept.local = tried.local;
    kept.global = tried.global;
    kept.symbols = tried.symbols;
    probe.set_frame_subtree(j, f, kept.local.data());
  };
  // The frame rounded, every joint under its parent as rounded.
  kept.local.resize(J);
  kept.global.resize(J);
  kept.symbols.assign(symbols.begin(), symbols.end());
  for (int d = 0; d < J; ++d) {
    if (governed_index[d] >= 0 && !round_joint(kept, d)) {
      choice.missed = true;  // the trial fails, as the pyramid fails such a symbol
      return;
    }
    place(kept, d);
  }
  for (int root = 0; root < J; ++root) {
    if (skeleton.joints[root].parent < 0) probe.set_frame_subtree(root, f, kept.local.data());
  }
  // Where the frame misses, the symbol that helps most moves to the other neighbour of its
  // exact value, one at a time, as in choose_frame_details (a joint's move rounds those below it
  // again).
  std::int32_t* v = kept.symbols.data();
  repair(
      v, kept.symbols.size(), kept.symbols.size(), [&](std::size_t c) { return exact(kept, c); },
      probe.frame_max_err(f), limit,
      [&](std::size_t c, const std::int32_t* w) {
        return set_tried(governed[c / 3], w)
                   ? probe.frame_error_with(governed[c / 3], f, tried.local.data())
                   : std::numeric_limits<double>::infinity();
      },
      [&](std::size_t c) { keep(governed[c / 3], v + c / 3 * 3); });
  // Then, parents first (a joint's exact value is known once its parent is chosen), each joint's
  // moves towards 0. Such a move makes the joints below compensate, with symbols that may grow:
  // it is kept only where the subtree's symbols then cost less, by an estimate of their bits
  // (about an Elias gamma code's: 1 + 2 log2(1 + |s|) for s != 0).
  auto cost = [&](const State& s, int j) {
    double bits = 0.0;
    for (int d : source_.subtree[j]) {
      const int g = governed_index[d];
      for (int a = 0; a < 3 && g >= 0; ++a) {
        const std::int32_t q = s.symbols[3 * static_cast<std::size_t>(g) + a];
        if (q != 0) bits += 1.0 + 2.0 * std::log2(1.0 + std::abs(static_cast<double>(q)));
      }
    }
    return bits;
  };
  for (const int j : governed) {
    zero_rounds(choice.rounds, 1, [&](ZeroMove move, std::size_t) {
      const std::int32_t* at = kept.symbols.data() + 3 * governed_index[j];
      std::int32_t w[3] = {at[0], at[1], at[2]};
      return move_towards_zero(
          move, w,
          [&](const std::int32_t* t) {
            return set_tried(j, t) && cost(tried, j) < cost(kept, j) &&
                   probe.frame_within_with(j, f, tried.local.data(), limit);
          },
          [&](const std::int32_t* t) { keep(j, t); });
    });
  }
  std::copy(kept.symbols.begin(), kept.symbols.end(), symbols.begin());
  if (probe.frame_max_err(f) > limit) choice.missed = true;
}

}  // namespace mocarc::codec::pga
