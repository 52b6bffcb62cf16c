#include "codec/pga/decoder.h"

#include <algorithm>
#include <string>
#include <vector>

#include "codec/pga/assembler.h"
#include "codec/pga/blocks.h"
#include "codec/pga/format.h"
#include "codec/pga/header.h"
#include "codec/pga/layout.h"
#include "codec/pga/pyramid_symbols.h"
#include "codec/pga/streams.h"
#include "codec/pga/symbol_plans.h"
#include "math/pyramid.h"

namespace mocarc::codec::pga {

namespace {

// Decodes frames [a, b) of segment p (frame numbers relative to the segment) into `out` at
// `out_first`.
Status decode_segment(const motion::Skeleton& skeleton, const SkeletonLayout& l, const Params& p,
                      std::span<const BlockRef> blocks, std::size_t a, std::size_t b,
                      SymbolPlans& plans, motion::Clip& out, std::size_t out_first) {
  const std::vector<StreamLayout> streams = streams_of(p, l);
  const Assembler assembler(skeleton, l, p);
  const std::size_t block_first = a / p.block_frames * p.block_frames;
  const std::size_t block_end = std::min<std::size_t>(
      p.frame_count, (b + p.block_frames - 1) / p.block_frames * p.block_frames);
  // Every block of the range must be there before frames are allocated for it, so a corrupt
  // frame count cannot demand a huge allocation.
  const std::size_t needed = (block_end - block_first + p.block_frames - 1) / p.block_frames;
  if (needed > blocks.size()) {
    return corrupt("the range needs " + std::to_string(needed) + " blocks, " +
                   std::to_string(blocks.size()) + " are stored");
  }
  // A range of whole blocks (any whole-clip decode) is decoded in place; others go through
  // their blocks' frames and are cut from them.
  const bool whole_blocks = a == block_first && b == block_end;
  motion::Clip blocks_frames;
  if (!whole_blocks) {
    blocks_frames.frame_time_s = p.frame_time_s;
    blocks_frames.joint_count = skeleton.joint_count();
    blocks_frames.translated_joints = skeleton.translated_joints();
    blocks_frames.resize(block_end - block_first);
  }
  motion::Clip& decoded = whole_blocks ? out : blocks_frames;
  const std::size_t decoded_first = whole_blocks ? out_first : 0;  // where block_first goes

  const int k = p.k();
  const std::vector<double> coefficient_steps(k, p.coefficient_step);
  const std::vector<double> target_steps(3 * l.targets.size(), p.target_step);
  const std::vector<double> translation_steps(3 * moving_count(p), p.translation_step);
  const std::vector<double> position_steps(3, p.root_position_step);
  const std::vector<double>& residual_steps = p.residual_steps;
  std::vector<std::vector<std::int32_t>> symbols;
  for (std::size_t bf = block_first; bf < block_end; bf += p.block_frames) {
    const std::size_t n = std::min<std::size_t>(p.block_frames, p.frame_count - bf);
    const std::size_t at = p.first_frame + bf;
    MOCARC_RETURN_IF_ERROR(block_symbols(blocks, at, n, streams, p.dropped_levels, plans, symbols));
    BlockSignals s;
    for (const StreamLayout& stream : streams) {
      const std::vector<std::int32_t>& sym = symbols[stream.id];
      std::size_t pos = 0;
      Status st;
      auto rows = [&](const std::vector<double>& steps, Eigen::MatrixXd& m) {
        return decode_rows(take_pyramid(sym, stream.id == kResiduals, pos, n, stream.dimension,
                                        false, 1.0, p.dropped_levels),
                           steps, m);
      };
      switch (stream.id) {
        case kRoot:
          st = rows(position_steps, s.root_position);
          if (!st) break;
          s.root_rotation.resize(n);
          st = math::decode(
              take_pyramid(sym, false, pos, n, 3, true, p.root_rotation_step, p.dropped_levels),
              s.root_rotation);
          break;
        case kCoefficients:
          st = rows(coefficient_steps, s.coefficients);
          break;
        case kEndJoints:
          st = rows(target_steps, s.targets);
          break;
        case kTranslations:
          st = rows(translation_steps, s.translations);
          break;
        case kResiduals:
          st = rows(residual_steps, s.residuals);
          break;
      }
      if (!st)
        return corrupt(std::string("block ") + kStreamNames[stream.id] + " at frame " +
                       std::to_string(at) + ": " + st.error().message);
    }
    const std::size_t to = decoded_first + bf - block_first;
    assembler.base(s, n, decoded, to);
    assembler.add_residuals(s, n, decoded, to);
    assembler.project_subsets(n, decoded, to);
  }
  if (!whole_blocks) copy_frames(decoded, a - block_first, b - a, out, out_first);
  return Status::success();
}

}  // namespace

void copy_frames(const motion::Clip& from, std::size_t from_first, std::size_t n, motion::Clip& to,
                 std::size_t to_first) {
  const std::size_t joints = from.joint_count;
  const std::size_t slots = from.translated_joints.size();
  std::copy_n(from.rotations.begin() + from_first * joints, n * joints,
              to.rotations.begin() + to_first * joints);
  std::copy_n(from.translations.begin() + from_first * slots, n * slots,
              to.translations.begin() + to_first * slots);
}

Result<motion::Clip> decode_clip(const motion::Skeleton& skeleton, ByteView header,
                                 std::span<const ModelRef> models, std::span<const BlockRef> blocks,
                                 std::size_t total_frames, std::size_t first, std::size_t count) {
  if (first > total_frames || count > total_frames - first) {
    return make_error(ErrorCode::kUsage, "pga: frames " + std::to_string(first) + ".." +
                                             std::to_string(first + count) +
                                             " are outside the clip's " +
                                             std::to_string(total_frames));
  }
  const SkeletonLayout l = layout_of(skeleton);
  auto h = read_header(header, models, skeleton, l, total_frames);
  if (!h) return h.error();
  motion::Clip out;
  out.frame_time_s = h->frame_time_s;
  out.joint_count = skeleton.joint_count();
  out.translated_joints = skeleton.translated_joints();
  out.resize(count);
  SymbolPlans plans;
  for (const Params& p : h->segments) {
    const std::size_t a = std::max<std::size_t>(first, p.first_frame);
    const std::size_t b = std::min<std::size_t>(first + count, p.first_frame + p.frame_count);
    if (a >= b) continue;
    MOCARC_RETURN_IF_ERROR(decode_segment(skeleton, l, p, blocks, a - p.first_frame,
                                          b - p.first_frame, plans, out, a - first));
  }
  out.euler_anchors =
      motion::anchors_of_range(h->euler_anchors, skeleton.joint_count(), first, count);
  return out;
}

}  // namespace mocarc::codec::pga
