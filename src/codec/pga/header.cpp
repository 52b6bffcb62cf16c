#include "codec/pga/header.h"

#include <cmath>
#include <limits>

#include "codec/euler_anchor_section.h"
#include "codec/pga/format.h"
#include "codec/pose_model.h"
#include "core/blob.h"
#include "core/hash.h"

namespace mocarc::codec::pga {

namespace {

constexpr std::uint64_t kMaxSegments = 1u << 20;
constexpr std::uint64_t kMaxHeaderModels = 1u << 16;

// How a listed translation slot is stored.
enum SlotKind : std::uint8_t { kSlotMoving = 0, kSlotConstant = 1 };

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

void write_hash(const std::string& hex, ByteWriter& w) {
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
    w.u8(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
}

std::string hex_of(ByteView bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out.push_back(kDigits[b >> 4]);
    out.push_back(kDigits[b & 15]);
  }
  return out;
}

void write_segment(const Params& p, ByteWriter& w) {
  w.varint(p.frame_count);
  w.varint(static_cast<std::uint64_t>(p.model_index + 1));
  w.varint(p.block_frames);
  w.u8(static_cast<std::uint8_t>(p.variant));
  w.varint(p.k());
  w.u8(static_cast<std::uint8_t>(p.dropped_levels));
  // Only the steps of streams the segment has (the translation step after the slots).
  w.f32(static_cast<float>(p.root_position_step));
  w.f32(static_cast<float>(p.root_rotation_step));
  if (p.k() > 0 && p.variant == PgaVariant::kCoefficients)
    w.f32(static_cast<float>(p.coefficient_step));
  if (p.k() > 0 && p.variant == PgaVariant::kIk) w.f32(static_cast<float>(p.target_step));
  // The slots that are not the skeleton's offset (most are not animated), by index.
  w.varint(p.slot_moving.size());
  std::vector<std::size_t> listed;
  for (std::size_t o = 0; o < p.slot_moving.size(); ++o) {
    if (p.slot_moving[o] || !p.slot_is_offset[o]) listed.push_back(o);
  }
  w.varint(listed.size());
  std::size_t next = 0;
  for (std::size_t o : listed) {
    w.varint(o - next);  // slots skipped since the last one listed
    next = o + 1;
    if (p.slot_moving[o]) {
      w.u8(kSlotMoving);
    } else {
      w.u8(kSlotConstant);
      for (int a = 0; a < 3; ++a) w.f32(static_cast<float>(p.slot_constant[o][a]));
    }
  }
  if (moving_count(p) > 0) w.f32(static_cast<float>(p.translation_step));
  w.u8(p.residuals ? 1 : 0);
  if (p.residuals) {
    w.f32(static_cast<float>(p.residual_base));
    for (int e : p.residual_exponents) w.varint(static_cast<std::uint64_t>(e));
  }
}

Status read_segment(ByteReader& r, const SkeletonLayout& l, const motion::Skeleton& skeleton,
                    std::size_t model_count, Params& p, std::uint64_t& k) {
  const std::string where = "segment at frame " + std::to_string(p.first_frame);
  std::uint64_t frames = 0, model = 0, block = 0, slots = 0;
  std::uint8_t variant = 0, dropped = 0, residuals = 0;
  if (!r.varint(frames) || !r.varint(model) || !r.varint(block) || !r.u8(variant) || !r.varint(k) ||
      !r.u8(dropped)) {
    return r.error();
  }
  if (frames == 0 || frames > std::numeric_limits<std::uint32_t>::max())
    return corrupt(where + ": frame count " + std::to_string(frames) + " out of range");
  if (model > model_count)
    return corrupt(where + ": model " + std::to_string(model) + " of " +
                   std::to_string(model_count));
  if (model == 0 && (k > 0 || !l.governed.empty())) return corrupt(where + ": names no model");
  if (block == 0 || block > kMaxBlockFrames)
    return corrupt(where + ": block size " + std::to_string(block) + " out of range");
  if (variant > 1) return corrupt(where + ": unknown variant " + std::to_string(variant));
  if (k > kMaxComponents || k > 3 * l.governed.size())
    return corrupt(where + ": impossible component count " + std::to_string(k));
  if (dropped > kMaxPyramidLevels)
    return corrupt(where + ": dropped levels " + std::to_string(dropped) + " out of range");
  p.frame_count = static_cast<std::uint32_t>(frames);
  p.model_index = static_cast<int>(model) - 1;
  p.block_frames = static_cast<std::uint32_t>(block);
  p.variant = static_cast<PgaVariant>(variant);
  p.dropped_levels = dropped;
  auto step = [&](double& out) -> Status {
    float v = 0;
    if (!r.f32(v)) return r.error();
    if (!positive_finite(v)) return corrupt(where + ": bad quantisation step");
    out = v;
    return Status::success();
  };
  // Only the steps of the segment's streams are stored (the others are never read: 1 stands in).
  p.coefficient_step = p.target_step = p.translation_step = 1.0;
  MOCARC_RETURN_IF_ERROR(step(p.root_position_step));
  MOCARC_RETURN_IF_ERROR(step(p.root_rotation_step));
  if (k > 0 && p.variant == PgaVariant::kCoefficients)
    MOCARC_RETURN_IF_ERROR(step(p.coefficient_step));
  if (k > 0 && p.variant == PgaVariant::kIk) MOCARC_RETURN_IF_ERROR(step(p.target_step));
  if (!r.varint(slots)) return r.error();
  if (slots != l.other_slots.size())
    return corrupt(where + ": translation slots do not match the skeleton");
  p.slot_moving.assign(slots, 0);
  p.slot_is_offset.assign(slots, 1);
  p.slot_constant.assign(slots, Eigen::Vector3d::Zero());
  for (std::size_t o = 0; o < slots; ++o)
    p.slot_constant[o] = skeleton.joints[l.slot_joint[l.other_slots[o]]].offset;
  auto read_constant = [&](std::size_t o) -> Status {
    for (int a = 0; a < 3; ++a) {
      float v = 0;
      if (!r.f32(v)) return r.error();
      if (!std::isfinite(v)) return corrupt(where + ": non-finite constant translation");
      p.slot_constant[o][a] = v;
    }
    p.slot_is_offset[o] = 0;
    return Status::success();
  };
  auto read_kind = [&](std::size_t o) -> Status {
    std::uint8_t kind = 0;
    if (!r.u8(kind)) return r.error();
    if (kind == kSlotMoving) {
      p.slot_moving[o] = 1;
      p.slot_is_offset[o] = 0;
      return Status::success();
    }
    if (kind == kSlotConstant) return read_constant(o);
    return corrupt(where + ": bad slot kind " + std::to_string(kind));
  };
  std::uint64_t listed = 0;
  if (!r.varint(listed)) return r.error();
  if (listed > slots) return corrupt(where + ": " + std::to_string(listed) + " slots listed");
  std::size_t next = 0;
  for (std::uint64_t i = 0; i < listed; ++i) {
    std::uint64_t skip = 0;
    if (!r.varint(skip)) return r.error();
    if (skip >= slots - next) return corrupt(where + ": slot index out of range");
    next += static_cast<std::size_t>(skip);
    MOCARC_RETURN_IF_ERROR(read_kind(next));
    ++next;
  }
  if (moving_count(p) > 0) {
    // The translation step follows the slots it quantises.
    MOCARC_RETURN_IF_ERROR(step(p.translation_step));
  }

  if (!r.u8(residuals) || residuals > 1)
    return residuals > 1 ? corrupt(where + ": bad residual flag") : r.error();
  p.residuals = residuals == 1;
  if (p.residuals) {
    float base = 0;
    if (!r.f32(base)) return r.error();
    if (!positive_finite(base)) return corrupt(where + ": bad residual base step");
    std::vector<int> exponents(3 * l.governed.size());
    for (int& e : exponents) {
      std::uint64_t v = 0;
      if (!r.varint(v)) return r.error();
      if (v > kMaxResidualExponent)
        return corrupt(where + ": residual step exponent " + std::to_string(v) + " out of range");
      e = static_cast<int>(v);
    }
    set_residual_grid(p, base, std::move(exponents));
    for (double step : p.residual_steps) {
      if (!positive_finite(step)) return corrupt(where + ": bad residual step");
    }
  }
  return Status::success();
}

// The header's payload; the models are attached by attach_models.
Result<Header> read_header_payload(ByteReader& r, const SkeletonLayout& l,
                                   const motion::Skeleton& skeleton) {
  Header h;
  std::uint64_t frames = 0, models = 0, segments = 0;
  if (!r.varint(frames) || !r.f64(h.frame_time_s) || !r.varint(models)) return r.error();
  if (frames > std::numeric_limits<std::uint32_t>::max())
    return corrupt("frame count " + std::to_string(frames) + " out of range");
  if (models > kMaxHeaderModels) return corrupt(std::to_string(models) + " models, too many");
  h.frame_count = static_cast<std::uint32_t>(frames);
  for (std::uint64_t m = 0; m < models; ++m) {
    ByteView hash;
    if (!r.bytes(16, hash)) return r.error();
    h.model_hashes.push_back(hex_of(hash));
  }
  if (!r.varint(segments)) return r.error();
  if (segments > kMaxSegments || segments > frames + 1)
    return corrupt(std::to_string(segments) + " segments for " + std::to_string(frames) +
                   " frames");
  std::uint64_t next = 0;
  for (std::uint64_t s = 0; s < segments; ++s) {
    Params p;
    p.first_frame = static_cast<std::uint32_t>(next);
    p.frame_time_s = h.frame_time_s;
    std::uint64_t k = 0;
    MOCARC_RETURN_IF_ERROR(read_segment(r, l, skeleton, models, p, k));
    next += p.frame_count;
    if (next > frames)
      return corrupt("segments run past the clip's " + std::to_string(frames) + " frames");
    h.components.push_back(static_cast<int>(k));
    h.segments.push_back(std::move(p));
  }
  if (next != frames)
    return corrupt("segments cover " + std::to_string(next) + " of " + std::to_string(frames) +
                   " frames");
  auto anchors = read_euler_anchors(r, skeleton, frames, "pga header");
  if (!anchors) return anchors.error();
  h.euler_anchors = std::move(*anchors);
  if (!r.at_end()) return corrupt("trailing bytes in the header");
  return h;
}

// Finds, checks and dequantises the models the header names.
Status attach_models(Header& h, std::span<const ModelRef> models, const SkeletonLayout& l) {
  std::vector<QuantisedPoseModel> parsed;
  for (const std::string& hash : h.model_hashes) {
    const ModelRef* found = nullptr;
    for (const ModelRef& m : models) {
      if (m.content_hash == hash) found = &m;
    }
    if (!found) return corrupt("model " + hash + " is missing");
    if (content_hash_hex(found->payload) != hash)
      return corrupt("model " + hash + " does not match its hash");
    auto q = read_pose_model(found->payload, "pga model " + hash);
    if (!q) return q.error();
    if (q->joint_count() != static_cast<int>(l.governed.size()))
      return corrupt("model " + hash + " governs " + std::to_string(q->joint_count()) +
                     " joints, the skeleton " + std::to_string(l.governed.size()));
    parsed.push_back(std::move(*q));
  }
  for (std::size_t s = 0; s < h.segments.size(); ++s) {
    Params& p = h.segments[s];
    const int k = h.components[s];
    if (p.model_index < 0) {
      set_model(p, QuantisedPoseModel{}, l.governed);
      continue;
    }
    const QuantisedPoseModel& q = parsed[p.model_index];
    if (k > q.component_count())
      return corrupt("a segment uses " + std::to_string(k) + " components of model " +
                     h.model_hashes[p.model_index] + ", which has " +
                     std::to_string(q.component_count()));
    set_model(p, q.truncated(k), l.governed);
  }
  return Status::success();
}

}  // namespace

std::size_t segment_bytes(const Params& p) {
  ByteWriter w;
  write_segment(p, w);
  return w.size();
}

Bytes write_header(const Header& h, const motion::Skeleton& skeleton) {
  ByteWriter w;
  w.varint(h.frame_count);
  w.f64(h.frame_time_s);
  w.varint(h.model_hashes.size());
  for (const std::string& hash : h.model_hashes) write_hash(hash, w);
  w.varint(h.segments.size());
  for (const Params& p : h.segments) write_segment(p, w);
  write_euler_anchors(w, skeleton, h.euler_anchors);
  return frame_blob(BlobKind::kPgaHeader, kPgaFormatVersion, w.buffer());
}

Result<Header> read_header(ByteView blob, std::span<const ModelRef> models,
                           const motion::Skeleton& skeleton, const SkeletonLayout& l,
                           std::size_t total_frames) {
  auto opened = open_current(blob, BlobKind::kPgaHeader, "pga header");
  if (!opened) return opened.error();
  ByteReader r(opened->payload, "pga header");
  Result<Header> h = read_header_payload(r, l, skeleton);
  if (!h) return h;
  if (h->frame_count != total_frames)
    return corrupt("header holds " + std::to_string(h->frame_count) + " frames, the clip " +
                   std::to_string(total_frames));
  if (!std::isfinite(h->frame_time_s) || h->frame_time_s <= 0.0)
    return corrupt("bad frame time in the header");
  MOCARC_RETURN_IF_ERROR(attach_models(*h, models, l));
  return h;
}

Result<PgaStats> inspect_header(ByteView header) {
  auto opened = open_current(header, BlobKind::kPgaHeader, "pga header");
  if (!opened) return opened.error();
  ByteReader r(opened->payload, "pga header");
  std::uint64_t frames = 0, block = 0, k = 0, models = 0, segments = 0, seg_frames = 0, model = 0;
  double frame_time = 0;
  std::uint8_t variant = 0;
  ByteView hash;
  if (!r.varint(frames) || !r.f64(frame_time) || !r.varint(models)) return r.error();
  for (std::uint64_t m = 0; m < models; ++m) {
    if (!r.bytes(16, hash)) return r.error();
  }
  if (!r.varint(segments)) return r.error();
  if (segments == 0) return PgaStats{};
  if (!r.varint(seg_frames) || !r.varint(model) || !r.varint(block) || !r.u8(variant) ||
      !r.varint(k)) {
    return r.error();
  }
  if (variant > 1) return corrupt("unknown variant");
  return PgaStats{static_cast<PgaVariant>(variant), static_cast<int>(k)};
}

}  // namespace mocarc::codec::pga
