#include "service/decoded_frames.h"

#include <algorithm>
#include <string>

#include "motion/pose_channels.h"
#include "service/clip_codec.h"

namespace mocarc::service {

Result<motion::Clip> decode_clip_frames(const store::ClipPayload& head,
                                        std::span<const store::StoredBlock> blocks,
                                        std::int64_t first, std::int64_t count) {
  auto clip = decode_range(head, blocks, first, count);
  if (!clip) return clip.error();
  if (clip->frame_count != static_cast<std::size_t>(count)) {
    return make_error(ErrorCode::kCorrupt, "clip " + std::to_string(head.record.id) + ": frames " +
                                               std::to_string(first) + " + " +
                                               std::to_string(count) + " decoded to " +
                                               std::to_string(clip->frame_count) + " frames");
  }
  return clip;
}

Result<DecodedFrames> decode_frames(const store::ClipPayload& head,
                                    std::span<const store::StoredBlock> blocks, std::int64_t first,
                                    std::int64_t count) {
  auto clip = decode_clip_frames(head, blocks, first, count);
  if (!clip) return clip.error();
  DecodedFrames out;
  out.rows = motion::PoseChannels(head.skeleton).all_rows(*clip);
  out.clip = std::move(*clip);
  return out;
}

DecodedFrames cut_range(std::span<const FramePiece> pieces, std::int64_t first,
                        std::int64_t count) {
  DecodedFrames out;
  if (pieces.empty()) return out;
  const motion::Clip& model = pieces.front().frames->clip;
  const std::size_t pieces_frames = std::max<std::size_t>(1, model.frame_count);
  const std::size_t n = pieces.front().frames->rows.size() / pieces_frames;
  const std::int64_t end = first + count;
  out.clip.frame_time_s = model.frame_time_s;
  out.clip.joint_count = model.joint_count;
  out.clip.translated_joints = model.translated_joints;
  out.clip.rotations.reserve(static_cast<std::size_t>(count) * model.joint_count);
  out.clip.translations.reserve(static_cast<std::size_t>(count) * model.translated_joints.size());
  out.rows.reserve(static_cast<std::size_t>(count) * n);
  for (const FramePiece& piece : pieces) {
    const std::int64_t piece_end =
        piece.first_frame + static_cast<std::int64_t>(piece.frames->clip.frame_count);
    const auto lo =
        static_cast<std::size_t>(std::max(first, piece.first_frame) - piece.first_frame);
    const auto hi = static_cast<std::size_t>(std::min(end, piece_end) - piece.first_frame);
    if (hi <= lo) continue;
    out.clip.append(piece.frames->clip, lo, hi - lo);
    const auto& rows = piece.frames->rows;
    out.rows.insert(out.rows.end(), rows.begin() + static_cast<std::ptrdiff_t>(lo * n),
                    rows.begin() + static_cast<std::ptrdiff_t>(hi * n));
  }
  return out;
}

}  // namespace mocarc::service
