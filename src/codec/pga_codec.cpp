// The PGA codec (pga_codec.h): header, blocks, decoder and the encoder's stages in one file,
// past the ~700 lines of a room. It is to be split by stage under src/codec/pga/ (issue 18);
// until then its sections are marked "// --- NAME ---".
#include "codec/pga_codec.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "codec/euler_anchor_section.h"
#include "codec/multiplier_search.h"
#include "codec/pose_model.h"
#include "codec/segmentation.h"
#include "codec/step_allocation.h"
#include "codec/symbol_coding.h"
#include "core/blob.h"
#include "core/hash.h"
#include "math/ik.h"
#include "math/pga.h"
#include "math/pyramid.h"
#include "math/so3.h"
#include "motion/error_probe.h"
#include "motion/euler.h"
#include "motion/kinematics.h"

namespace mocarc::codec {

namespace {

constexpr int kMaxComponents = 24;
constexpr int kMaxPyramidLevels = 10;
constexpr std::uint32_t kMaxBlockFrames = 4096;
constexpr std::uint64_t kMaxSegments = 1u << 20;
constexpr std::uint64_t kMaxHeaderModels = 1u << 16;
// Rounds of step raising under a tolerance (each raises a step by an octave at most).
constexpr int kMaxRefinementPasses = 32;
// Residual step exponents (eighth octaves above the segment's base step).
constexpr std::uint64_t kMaxResidualExponent = 255;

enum StreamId : std::uint8_t {
  kRoot = 0,
  kCoefficients = 1,
  kEndJoints = 2,
  kTranslations = 3,
  kResiduals = 4
};
constexpr const char* kStreamNames[] = {"root", "coefficients", "end_joints", "translations",
                                        "residuals"};
constexpr int kStreamKinds = 5;

Error corrupt(const std::string& message) {
  return make_error(ErrorCode::kCorrupt, "pga: " + message);
}

// Opens a header or block blob, which must be of kPgaFormatVersion (open_blob takes any version
// up to it).
Result<OpenedBlob> open_current(ByteView blob, BlobKind kind, const std::string& what) {
  auto opened = open_blob(blob, kind, kPgaFormatVersion, what);
  if (!opened) return opened.error();
  if (opened->format_version != kPgaFormatVersion) {
    return make_error(ErrorCode::kCorrupt, what + ": written by an unreleased mocarc format " +
                                               std::to_string(opened->format_version) +
                                               "; re-ingest");
  }
  return opened;
}

// What the skeleton fixes: derived alike by encoder and decoder.
struct SkeletonLayout {
  std::vector<int> governed;       // non-root joints with rotation channels
  std::vector<int> subset_joints;  // joints with 1 or 2 rotation channels
  std::vector<int> parents;
  std::vector<math::IkTarget> targets;  // the extremities: every leaf (its End Site if any)
  int root_slot = -1;                   // translated slot of joint 0, or -1
  std::vector<int> other_slots;         // translated slots of the other joints
  std::vector<int> slot_joint;          // joint of each translated slot
};

SkeletonLayout layout_of(const motion::Skeleton& s) {
  SkeletonLayout l;
  std::vector<int> children(s.joint_count(), 0);
  for (int j = 0; j < s.joint_count(); ++j) {
    l.parents.push_back(s.joints[j].parent);
    if (s.joints[j].parent >= 0) ++children[s.joints[j].parent];
  }
  int slot = 0;
  for (int j = 0; j < s.joint_count(); ++j) {
    const motion::RotationOrder order = s.rotation_order(j);
    if (j > 0 && order.count > 0) l.governed.push_back(j);
    if (order.count == 1 || order.count == 2) l.subset_joints.push_back(j);
    if (children[j] == 0 && j > 0) {
      l.targets.push_back({j, s.joints[j].end_site.value_or(Eigen::Vector3d::Zero())});
    }
    if (s.has_translation(j)) {
      if (j == 0) {
        l.root_slot = slot;
      } else {
        l.other_slots.push_back(slot);
      }
      l.slot_joint.push_back(j);
      ++slot;
    }
  }
  return l;
}

// How a listed translation slot is stored.
enum SlotKind : std::uint8_t { kSlotMoving = 0, kSlotConstant = 1 };

// Everything one segment's decoding needs: frames [first_frame, first_frame + frame_count) of
// the clip, with the first k components of one model.
struct Params {
  std::uint32_t first_frame = 0;
  std::uint32_t frame_count = 0;
  std::uint32_t block_frames = 256;
  double frame_time_s = 0.0;
  PgaVariant variant = PgaVariant::kCoefficients;
  int model_index = -1;          // into the header's model list (-1: none)
  QuantisedPoseModel quantised;  // k components, as stored
  math::PgaModel model;          // dequantised, k columns
  double root_position_step = 1.0;
  double root_rotation_step = 1.0;
  double coefficient_step = 1.0;               // kCoefficients
  double target_step = 1.0;                    // kIk
  double translation_step = 1.0;               // moving non-root translations
  std::vector<std::uint8_t> slot_moving;       // per other slot: 1 = stream, 0 = constant
  std::vector<std::uint8_t> slot_is_offset;    // per constant slot: the skeleton's offset
  std::vector<Eigen::Vector3d> slot_constant;  // per other slot (used when constant)
  bool residuals = false;
  // Per governed joint and axis (3 per joint), stored as residual_base * 2^(exponent / 8).
  std::vector<double> residual_steps;
  double residual_base = 0.0;
  std::vector<int> residual_exponents;
  int dropped_levels = 0;  // finest pyramid levels omitted in every stream

  int k() const { return model.component_count(); }
};

// Steps and constants are stored as f32; the encoder works with the stored values.
double stored(double v) { return static_cast<double>(static_cast<float>(v)); }

// 2^(e/8), the same on every machine: a table of eighth octaves and an exact power of two.
double eighth_octaves(int e) {
  static constexpr double kEighth[8] = {1.0,
                                        1.0905077326652576592,
                                        1.1892071150027210667,
                                        1.2968395546510096659,
                                        1.4142135623730950488,
                                        1.5422108254079408236,
                                        1.6817928305074290861,
                                        1.8340080864093424635};
  return std::ldexp(kEighth[e & 7], e >> 3);
}

double residual_step(double base, int exponent) { return stored(base * eighth_octaves(exponent)); }

// Residual steps from their stored form: a base step and eighth-octave exponents.
void set_residual_grid(Params& p, double base, std::vector<int> exponents) {
  p.residual_base = stored(base);
  p.residual_exponents = std::move(exponents);
  p.residual_steps.clear();
  for (int e : p.residual_exponents) p.residual_steps.push_back(residual_step(p.residual_base, e));
}

// Per joint steps rounded down onto the grid of the smallest, for all three axes of each.
void snap_residual_steps(Params& p, const std::vector<double>& joint_steps) {
  double base = std::numeric_limits<double>::infinity();
  for (double step : joint_steps) base = std::min(base, step);
  if (!std::isfinite(base) || base <= 0.0) base = 1.0;
  base = stored(base);
  std::vector<int> exponents;
  for (double step : joint_steps) {
    const double e = std::isfinite(step) ? std::floor(8.0 * std::log2(step / base) + 1e-9) : 0.0;
    const int clamped =
        static_cast<int>(std::clamp(e, 0.0, static_cast<double>(kMaxResidualExponent)));
    exponents.insert(exponents.end(), 3, clamped);
  }
  set_residual_grid(p, base, std::move(exponents));
}

void set_model(Params& p, QuantisedPoseModel q, const std::vector<int>& governed) {
  p.model = q.dequantise(governed);
  p.quantised = std::move(q);
}

int pyramid_levels(std::size_t n) {
  int levels = 0;
  while (levels < kMaxPyramidLevels && (std::size_t{2} << levels) < n) ++levels;
  return levels;
}

// The finest `dropped` levels are omitted (no symbols; the decoder interpolates), as the paper
// drops the highest levels of detail where the error target allows.
math::PyramidQuantisation unit_quantisation(std::size_t n, double step, int dropped) {
  math::PyramidQuantisation q;
  q.levels = pyramid_levels(n);
  q.coarse_step = step;
  q.detail_steps.assign(q.levels, step);
  for (int l = 0; l < std::min(dropped, q.levels); ++l) {
    q.detail_steps[l] = std::numeric_limits<double>::infinity();
  }
  return q;
}

// Symbols of a quantised pyramid, coarse first, then levels finest first. Residual streams lay
// each level out component by component (one joint axis's corrections are alike, and zstd gains
// 7 to 11% there); the others keep the pyramid's sample-major order, which measured smaller.
void append_component_major(const std::vector<std::int32_t>& sample_major, int dimension,
                            std::vector<std::int32_t>& out) {
  const std::size_t samples = dimension > 0 ? sample_major.size() / dimension : 0;
  for (int c = 0; c < dimension; ++c) {
    for (std::size_t m = 0; m < samples; ++m) out.push_back(sample_major[m * dimension + c]);
  }
}

void append_symbols(const math::QuantisedPyramid& p, bool component_major,
                    std::vector<std::int32_t>& out) {
  const int dimension = component_major ? p.dimension : 1;
  append_component_major(p.coarse_symbols, dimension, out);
  for (const auto& level : p.detail_symbols) append_component_major(level, dimension, out);
}

std::vector<std::int32_t> take_component_major(const std::vector<std::int32_t>& symbols,
                                               std::size_t& pos, std::size_t samples,
                                               int dimension) {
  std::vector<std::int32_t> sample_major(samples * dimension);
  for (int c = 0; c < dimension; ++c) {
    for (std::size_t m = 0; m < samples; ++m) sample_major[m * dimension + c] = symbols[pos++];
  }
  return sample_major;
}

std::size_t symbol_count(std::size_t n, int dimension, int dropped) {
  const int levels = pyramid_levels(n);
  std::size_t count = math::pyramid_coarse_count(n, levels);
  for (int l = dropped + 1; l <= levels; ++l) count += math::pyramid_detail_count(n, l);
  return count * dimension;
}

// Rebuilds a pyramid of `dimension` components over n samples from symbols at `pos`.
math::QuantisedPyramid take_pyramid(const std::vector<std::int32_t>& symbols, bool component_major,
                                    std::size_t& pos, std::size_t n, int dimension, bool rotations,
                                    double step, int dropped) {
  math::QuantisedPyramid p;
  p.rotations = rotations;
  p.dimension = dimension;
  p.sample_count = n;
  p.quantisation = unit_quantisation(n, step, dropped);
  const int levels = p.quantisation.levels;
  const int d = component_major ? dimension : 1;
  const std::size_t per = component_major ? 1 : dimension;
  p.coarse_symbols =
      take_component_major(symbols, pos, math::pyramid_coarse_count(n, levels) * per, d);
  for (int l = 1; l <= levels; ++l) {
    if (l <= dropped) {
      p.detail_symbols.emplace_back();
    } else {
      p.detail_symbols.push_back(
          take_component_major(symbols, pos, math::pyramid_detail_count(n, l) * per, d));
    }
  }
  return p;
}

// The decoded content of one block, before assembly into frames.
struct BlockSignals {
  Eigen::MatrixXd root_position;                  // 3 x n
  std::vector<Eigen::Quaterniond> root_rotation;  // n
  Eigen::MatrixXd coefficients;                   // k x n (kCoefficients)
  Eigen::MatrixXd targets;                        // 3m x n (kIk)
  Eigen::MatrixXd translations;                   // 3 x moving x n, normalised back to units
  Eigen::MatrixXd residuals;                      // 3 governed x n, radians
};

// Frames [0, n) of a block from its signals; writes into `clip` at `first`. Shared by the
// decoder and by the encoder's closed loop, so both see the same numbers.
struct Assembler {
  const motion::Skeleton& skeleton;
  const SkeletonLayout& layout;
  const Params& params;
  std::optional<math::IkProblem> ik;

  Assembler(const motion::Skeleton& s, const SkeletonLayout& l, const Params& p)
      : skeleton(s), layout(l), params(p) {
    if (p.variant == PgaVariant::kIk && !layout.governed.empty() && p.k() > 0) {
      math::IkSettings settings;
      settings.max_iterations = 6;
      settings.prior_weight = 1e-6;
      settings.form = math::PgaForm::kProduct;
      auto problem =
          math::IkProblem::create(layout.parents, p.model, p.k(), layout.targets, settings);
      if (problem) ik.emplace(std::move(*problem));
    }
  }

  // Base pose (no residuals) of block frames.
  void base(const BlockSignals& s, std::size_t n, motion::Clip& clip, std::size_t first) const {
    const int joints = skeleton.joint_count();
    std::vector<Eigen::Vector3d> local_t(joints);
    for (int j = 0; j < joints; ++j) local_t[j] = skeleton.joints[j].offset;
    std::vector<Eigen::Quaterniond> local_r(joints, Eigen::Quaterniond::Identity());
    std::optional<math::IkWorkspace> workspace;
    Eigen::VectorXd t = Eigen::VectorXd::Zero(params.k());
    if (ik) workspace.emplace(ik->make_workspace());
    std::vector<Eigen::Vector3d> target_points(layout.targets.size());
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t f = first + i;
      Eigen::Quaterniond* rot = clip.frame_rotations(f);
      Eigen::Vector3d* tr = clip.frame_translations(f);
      for (int j = 0; j < joints; ++j) rot[j] = Eigen::Quaterniond::Identity();
      rot[0] = s.root_rotation[i];
      std::size_t moving = 0;
      for (std::size_t o = 0; o < layout.other_slots.size(); ++o) {
        const int slot = layout.other_slots[o];
        tr[slot] = params.slot_moving[o]
                       ? Eigen::Vector3d(s.translations.block<3, 1>(3 * moving++, i))
                       : params.slot_constant[o];
        local_t[layout.slot_joint[slot]] = tr[slot];
      }
      if (layout.root_slot >= 0) tr[layout.root_slot] = s.root_position.col(i);
      if (params.k() == 0) {
        // No geodesics: the base is the mean pose, and residuals are taken about it.
        for (int i = 0; i < params.model.joint_count(); ++i)
          rot[params.model.joints[i]] = params.model.mean[i];
        continue;
      }
      if (params.variant == PgaVariant::kCoefficients) {
        math::pga_reconstruct_linear(params.model, s.coefficients.col(i), rot);
      } else if (ik) {
        for (std::size_t e = 0; e < target_points.size(); ++e)
          target_points[e] = s.targets.block<3, 1>(3 * e, i);
        math::IkFrame frame;
        frame.local_rotations = local_r.data();
        frame.local_translations = local_t.data();
        frame.root_rotation = s.root_rotation[i];
        frame.root_position = s.root_position.col(i);
        frame.targets = target_points.data();
        ik->solve(frame, t, *workspace);  // warm start: the previous frame's t
        math::pga_reconstruct(params.model, t, rot);
      }
    }
  }

  void add_residuals(const BlockSignals& s, std::size_t n, motion::Clip& clip,
                     std::size_t first) const {
    if (!params.residuals) return;
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Quaterniond* rot = clip.frame_rotations(first + i);
      for (std::size_t g = 0; g < layout.governed.size(); ++g) {
        const int j = layout.governed[g];
        rot[j] = rot[j] * math::so3_exp(s.residuals.block<3, 1>(3 * g, i));
      }
    }
  }

  // Joints with 1 or 2 rotation channels can only show rotations of that form: project there,
  // so that what is measured is what a BVH export holds.
  void project_subsets(std::size_t n, motion::Clip& clip, std::size_t first) const {
    for (int j : layout.subset_joints) {
      const motion::RotationOrder order = skeleton.rotation_order(j);
      for (std::size_t i = 0; i < n; ++i) {
        Eigen::Quaterniond& q = clip.frame_rotations(first + i)[j];
        q = expressible(order, q);
      }
    }
  }

  static Eigen::Quaterniond expressible(const motion::RotationOrder& order,
                                        const Eigen::Quaterniond& q) {
    double angles[3];
    motion::quaternion_to_euler(order, q, angles);
    return motion::euler_to_quaternion(order, angles);
  }
};

std::size_t moving_count(const Params& p) {
  return static_cast<std::size_t>(std::count(p.slot_moving.begin(), p.slot_moving.end(), 1));
}

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

// --- header -------------------------------------------------------------------------------------

// The whole clip: its segments in frame order, the models they name, and its Euler anchors.
struct Header {
  std::uint32_t frame_count = 0;
  double frame_time_s = 0.0;
  std::vector<std::string> model_hashes;
  std::vector<Params> segments;
  std::vector<int> components;  // per segment: how many of its model's it uses
  std::vector<motion::EulerAnchor> euler_anchors;
};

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

// --- blocks -------------------------------------------------------------------------------------

struct StreamLayout {
  StreamId id;
  int dimension;  // of the R^d pyramid (the root stream also holds an SO(3) pyramid)
};

std::vector<StreamLayout> streams_of(const Params& p, const SkeletonLayout& l) {
  std::vector<StreamLayout> s = {{kRoot, 3}};
  if (p.k() > 0) {
    if (p.variant == PgaVariant::kCoefficients) {
      s.push_back({kCoefficients, p.k()});
    } else {
      s.push_back({kEndJoints, 3 * static_cast<int>(l.targets.size())});
    }
  }
  const std::size_t moving = moving_count(p);
  if (moving > 0) s.push_back({kTranslations, 3 * static_cast<int>(moving)});
  if (p.residuals && !l.governed.empty())
    s.push_back({kResiduals, 3 * static_cast<int>(l.governed.size())});
  return s;
}

std::uint8_t stream_mask(const std::vector<StreamLayout>& streams) {
  std::uint8_t mask = 0;
  for (const StreamLayout& s : streams) mask |= static_cast<std::uint8_t>(1u << s.id);
  return mask;
}

std::size_t stream_symbol_count(const StreamLayout& s, std::size_t n, int dropped) {
  return symbol_count(n, s.dimension, dropped) + (s.id == kRoot ? symbol_count(n, 3, dropped) : 0);
}

// The coding order and contexts of one pyramid's symbols, stored from `offset` as
// append_symbols lays them out: coarse samples first, then every level, coarser levels before
// finer ones (so that a parent is known before its children), each component's samples in time
// order. Kinds: kind_base for coarse samples, kind_base + min(level, 4) for details.
void append_plan(std::size_t offset, std::size_t n, int dimension, int dropped,
                 bool component_major, int kind_base, SymbolPlan& plan) {
  const int levels = pyramid_levels(n);
  const auto d = static_cast<std::size_t>(dimension);
  // Where each level's symbols start (0: coarse) and how many samples it has.
  std::vector<std::size_t> start(levels + 1, 0), count(levels + 1, 0);
  count[0] = math::pyramid_coarse_count(n, levels);
  start[0] = offset;
  std::size_t next = offset + count[0] * d;
  for (int l = 1; l <= levels; ++l) {
    if (l <= dropped) continue;
    count[l] = math::pyramid_detail_count(n, l);
    start[l] = next;
    next += count[l] * d;
  }
  auto at = [&](int l, std::size_t c, std::size_t m) {
    return static_cast<std::int32_t>(component_major ? start[l] + c * count[l] + m
                                                     : start[l] + m * d + c);
  };
  auto add_level = [&](int l, int parent_level, std::uint8_t kind) {
    for (std::size_t c = 0; c < d; ++c) {
      for (std::size_t m = 0; m < count[l]; ++m) {
        SymbolContext sc;
        sc.index = static_cast<std::uint32_t>(at(l, c, m));
        sc.previous = m > 0 ? at(l, c, m - 1) : -1;
        sc.parent =
            parent_level > 0 && m / 2 < count[parent_level] ? at(parent_level, c, m / 2) : -1;
        sc.kind = kind;
        // The residuals' components (joint axes) differ most in how often they move, so their
        // activity is a context.
        if (component_major) sc.component = static_cast<std::int32_t>(c);
        plan.push_back(sc);
      }
    }
  };
  add_level(0, 0, static_cast<std::uint8_t>(kind_base));
  for (int l = levels; l > dropped; --l) {
    add_level(l, l < levels ? l + 1 : 0, static_cast<std::uint8_t>(kind_base + std::min(l, 4)));
  }
}

// A stream's plan: the root's section holds its position pyramid, then its orientation's. The
// blocks of a segment share their shape, so each thread keeps the last plan of each stream kind
// (the reference stays valid until the next call for that kind).
const SymbolPlan& plan_of(const StreamLayout& s, std::size_t n, int dropped) {
  struct Cached {
    int dimension = -1;
    std::size_t samples = 0;
    int dropped = -1;
    SymbolPlan plan;
  };
  thread_local std::array<Cached, kStreamKinds> cache;
  Cached& c = cache[s.id];
  if (c.dimension != s.dimension || c.samples != n || c.dropped != dropped) {
    c.plan.clear();
    c.plan.reserve(stream_symbol_count(s, n, dropped));
    append_plan(0, n, s.dimension, dropped, s.id == kResiduals, 0, c.plan);
    if (s.id == kRoot) append_plan(c.plan.size(), n, 3, dropped, false, 5, c.plan);
    c.dimension = s.dimension;
    c.samples = n;
    c.dropped = dropped;
  }
  return c.plan;
}

// One blob per block, every stream a section of its own (so that reports can say which stream
// holds which bytes). A section may be context-modelled; the encoder tries that only with
// `modelled` (its final encodings), since it costs more time than zstd.
Bytes write_block(std::uint32_t first, std::uint32_t count,
                  const std::vector<StreamLayout>& streams,
                  const std::vector<std::vector<std::int32_t>>& symbols, int zstd_level,
                  int dropped, bool modelled) {
  ByteWriter w;
  w.varint(first);
  w.varint(count);
  w.u8(stream_mask(streams));
  for (const StreamLayout& s : streams)
    write_section(symbols[s.id], zstd_level, modelled ? &plan_of(s, count, dropped) : nullptr, w);
  return frame_blob(BlobKind::kPgaBlock, kPgaFormatVersion, w.buffer());
}

// The symbols of every stream of the block at frame `bf` (n frames).
Status block_symbols(std::span<const BlockRef> blocks, std::size_t bf, std::size_t n,
                     const std::vector<StreamLayout>& streams, int dropped,
                     std::vector<std::vector<std::int32_t>>& symbols) {
  symbols.assign(kStreamKinds, {});
  const std::string where = "pga block at frame " + std::to_string(bf);
  const BlockRef* found = nullptr;
  for (const BlockRef& b : blocks) {
    if (b.first_frame == bf && b.stream == kPgaBlockStream) {
      if (found) return corrupt(where + ": stored twice");
      found = &b;
    }
  }
  if (!found) return corrupt(where + ": missing");
  auto opened = open_current(found->payload, BlobKind::kPgaBlock, where);
  if (!opened) return opened.error();
  ByteReader r(opened->payload, where);
  std::uint64_t block_start = 0, block_count = 0;
  std::uint8_t mask = 0;
  if (!r.varint(block_start) || !r.varint(block_count) || !r.u8(mask)) return r.error();
  if (block_start != bf || block_count != n)
    return corrupt(where + ": its header does not match its place");
  if (mask != stream_mask(streams))
    return corrupt(where + ": holds other streams than its segment");
  for (const StreamLayout& stream : streams) {
    MOCARC_RETURN_IF_ERROR(read_section(
        r, stream_symbol_count(stream, n, dropped),
        [&]() -> const SymbolPlan& { return plan_of(stream, n, dropped); }, symbols[stream.id],
        where + " " + kStreamNames[stream.id]));
  }
  if (!r.at_end()) return corrupt(where + ": trailing bytes");
  return Status::success();
}

// Divides each row of `samples` by its step: the pyramid then quantises with step 1.
Eigen::MatrixXd normalised(const Eigen::MatrixXd& samples, const std::vector<double>& row_steps) {
  Eigen::MatrixXd out = samples;
  for (Eigen::Index r = 0; r < out.rows(); ++r) out.row(r) /= row_steps[r];
  return out;
}

void denormalise(Eigen::MatrixXd& m, const std::vector<double>& row_steps) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) m.row(r) *= row_steps[r];
}

// Decodes a vector pyramid of `rows` components at unit step and scales rows back.
Status decode_rows(const math::QuantisedPyramid& q, const std::vector<double>& row_steps,
                   Eigen::MatrixXd& out) {
  out.resize(q.dimension, static_cast<Eigen::Index>(q.sample_count));
  MOCARC_RETURN_IF_ERROR(math::decode(q, out));
  denormalise(out, row_steps);
  return Status::success();
}

// --- encoder ------------------------------------------------------------------------------------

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
};

struct Trial {
  std::vector<EncodedBlock> blocks;
  motion::Clip decoded;
  // When asked for: every frame's local rotations before residuals (frame-major, per joint).
  std::vector<Eigen::Quaterniond> base_rotations;
  motion::ErrorStats stats;
  std::size_t bytes = 0;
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
};

// "k=3 -2 levels", "k=0 +residuals", "ik k=8": the coefficients variant is the one unnamed (every
// clip row and segment row holds this text).
std::string describe_variant(const Params& p) {
  return std::string(p.variant == PgaVariant::kIk ? "ik " : "") + "k=" + std::to_string(p.k()) +
         (p.residuals ? " +residuals" : "") +
         (p.dropped_levels > 0 ? " -" + std::to_string(p.dropped_levels) + " levels" : "");
}

// How far past the tolerance the root's choice may take a frame (DetailChoice::root_slack); the
// residuals' repair brings it back (docs/codec.md, Design decisions: The root's slack).
constexpr double kRootSlack = 1.1;

// The residual symbols of a trial's finest `levels`, chosen frame by frame in decoding order:
// `probe` starts with the decoded segment as rounded and follows the choices, and a frame's
// symbols move towards 0 where its points stay within `tolerance`.
struct DetailChoice {
  motion::ErrorProbe probe;
  double tolerance = 0.0;
  int levels = 0;
  int rounds = 1;  // of moves towards 0 per frame, at most (zero_rounds)
  // The root's symbols are chosen first, against tolerance * root_slack: the residuals' repair,
  // chosen next, brings a frame the root took past the tolerance back within it.
  double root_slack = 1.0;
  bool missed = false;                        // a frame stays past the tolerance: the trial fails
  std::vector<Eigen::Quaterniond> rotations;  // scratch: one per governed joint
};

// Encodes one segment (a clip of its own) with a model of its own or a given one.
class Encoder {
 public:
  Encoder(const motion::Skeleton& skeleton, const motion::Clip& segment, const PgaOptions& options,
          const QuantisedPoseModel* fixed_model, std::uint32_t frame_offset)
      : source_{skeleton, segment, layout_of(skeleton), {}, {}, {}, {}, {}, std::nullopt},
        options_(options),
        fixed_model_(fixed_model),
        frame_offset_(frame_offset) {}

  // `reference_spread`: under a distortion target, the RMS spread the target is relative to
  // (the whole clip's), so that segments meeting it make the clip meet it.
  Result<SegmentEncoding> run(const ErrorTarget& target, double reference_spread);
  // Under a tolerance, `e` (from run) with its rotation steps raised axis by axis, then its
  // finest residual symbols chosen frame by frame, each kept when smaller and still meeting the
  // target. Done once per segment, on the encoding kept, since it costs more than the search.
  SegmentEncoding refined(SegmentEncoding e, const ErrorTarget& target) const;

 private:
  // `shell_distance`: the metric a tolerance holds (0: joint positions).
  Status prepare(double shell_distance);
  void classify_slots(double threshold);
  Params params_for(PgaVariant variant, int k, bool residuals, const ErrorTarget& target,
                    double multiplier) const;
  // With `choice`, the residual symbols of the finest levels are chosen frame by frame (see
  // choose_details).
  Trial trial(const Params& p, int zstd_level, bool want_blocks, bool keep_base = false,
              DetailChoice* choice = nullptr) const;
  // Under a tolerance: `e` with the residual symbols of the finest pyramid levels moved towards
  // 0 wherever every point of their frame stays within, when that is smaller; otherwise `e`.
  SegmentEncoding choose_details(SegmentEncoding e, const ErrorTarget& target) const;
  // One frame f of those levels: `symbols` (rounded, 3 per governed joint), `prediction` and
  // `value` (in steps) as the pyramid gives them; `decoded` holds the frame's base rotations.
  void choose_frame_details(DetailChoice& choice, const std::vector<double>& steps, std::size_t f,
                            const Eigen::VectorXd& prediction,
                            Eigen::Ref<const Eigen::VectorXd> value, const motion::Clip& decoded,
                            std::span<std::int32_t> symbols) const;
  // The same for the root's orientation (its symbols at `step`), chosen before the residuals.
  void choose_root_details(DetailChoice& choice, double step, std::size_t f,
                           const Eigen::Quaterniond& prediction, const Eigen::Quaterniond& value,
                           std::span<std::int32_t> symbols) const;
  // And for the root's position (`prediction` and `value` in steps of `step`), chosen first.
  void choose_root_position_details(DetailChoice& choice, double step, std::size_t f,
                                    const Eigen::VectorXd& prediction,
                                    Eigen::Ref<const Eigen::VectorXd> value,
                                    std::span<std::int32_t> symbols) const;
  // Under a tolerance: raises the rotation steps one joint axis at a time while every frame
  // stays within.
  void refine_rotation_steps(Params& p, const ErrorTarget& target) const;
  std::size_t model_bytes(int k) const {
    return fixed_model_ ? 0 : write_pose_model(base_.quantised.truncated(k)).size();
  }
  double rms_spread() const { return source_.meter->rms_spread(); }
  bool passes(const motion::ErrorStats& s, const ErrorTarget& t) const { return t.met_by(s); }
  // The largest multiplier (codec/multiplier_search.h) whose trial meets the target.
  std::optional<double> search(PgaVariant variant, int k, bool residuals,
                               const ErrorTarget& target) const;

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
  int dropped_ = 0;  // finest pyramid levels omitted by params_for (set by run's search)
  // From the bound's steps, once per encode: per joint rotation step (radians, tangent form) and
  // whether the rate search scales it; the smallest position step.
  std::vector<double> rotation_step_;
  std::vector<bool> rotation_scalable_;
  double min_position_step_ = 0.0;
};

Status Encoder::prepare(double shell_distance) {
  const motion::Clip& clip = source_.clip;
  const motion::Skeleton& skeleton = source_.skeleton;
  const SkeletonLayout& l = source_.layout;
  const std::size_t F = clip.frame_count;
  base_.first_frame = frame_offset_;
  base_.frame_count = static_cast<std::uint32_t>(F);
  base_.frame_time_s = clip.frame_time_s;
  // Blocks of about block_seconds, a power of two frames.
  const double frames_per_block = options_.block_seconds / std::max(clip.frame_time_s, 1e-6);
  const std::uint32_t max_block = options_.max_block_frames;  // validated: 16..kMaxBlockFrames
  std::uint32_t block = 16;
  while (block < max_block && block * 1.5 < frames_per_block) block *= 2;
  base_.block_frames = block;

  source_.meter.emplace(skeleton, clip, shell_distance);
  const motion::ErrorMeter& meter = *source_.meter;

  source_.root_position.resize(F);
  source_.root_rotation.resize(F);
  for (std::size_t f = 0; f < F; ++f) {
    source_.root_position[f] = meter.position(f, 0);
    source_.root_rotation[f] = clip.frame_rotations(f)[0];
  }
  // End-joint targets.
  source_.targets.resize(3 * l.targets.size(), F);
  {
    std::vector<int> end_site_index(skeleton.joint_count(), -1);
    int next = skeleton.joint_count();
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      if (skeleton.joints[j].end_site) end_site_index[j] = next++;
    }
    for (std::size_t e = 0; e < l.targets.size(); ++e) {
      const int j = l.targets[e].joint;
      const int point = end_site_index[j] >= 0 ? end_site_index[j] : j;
      for (std::size_t f = 0; f < F; ++f)
        source_.targets.block<3, 1>(3 * e, f) = meter.position(f, point);
    }
  }

  // The model, quantised as stored; the coefficients project onto the quantised model.
  const int n = static_cast<int>(l.governed.size());
  if (fixed_model_) {
    set_model(base_, *fixed_model_, l.governed);
  } else if (n > 0 && F > 0) {
    math::PgaSettings settings;
    settings.max_components = std::min<int>({kMaxComponents, 3 * n, static_cast<int>(F)});
    auto model =
        math::build_pga(clip.rotations.data(), F, skeleton.joint_count(), l.governed, settings);
    if (!model) return model.error();
    set_model(base_, quantise(*model), l.governed);
  } else {
    QuantisedPoseModel identity;  // no frames: an identity mean, k = 0
    identity.mean_rotvec.assign(3 * l.governed.size(), 0.0f);
    set_model(base_, std::move(identity), l.governed);
  }
  const int K = base_.k();
  source_.coefficients.resize(K, F);
  if (K > 0) {
    Eigen::VectorXd t(K);
    for (std::size_t f = 0; f < F; ++f) {
      math::pga_project(base_.model, clip.frame_rotations(f), t);
      source_.coefficients.col(f) = t;
    }
  }
  reach_ = rotation_reach(skeleton, clip, shell_distance);
  // Which points each joint's rotation moves: every point whose chain passes below the joint.
  const int joints = skeleton.joint_count();
  std::vector<int> point_joint(meter.point_count());
  for (int j = 0; j < joints; ++j) point_joint[j] = j;
  for (int j = 0, next = joints; j < joints; ++j) {
    if (skeleton.joints[j].end_site) point_joint[next++] = j;
  }
  moment_.assign(joints, 0.0);
  moved_points_.assign(joints, 0);
  const std::size_t stride = std::max<std::size_t>(1, F / 64);  // a sample of frames suffices
  std::size_t sampled = 0;
  for (std::size_t f = 0; f < F; f += stride, ++sampled) {
    for (int p = 0; p < meter.point_count(); ++p) {
      // An End Site moves with its own joint's rotation; a joint only with its ancestors'.
      for (int a = p < joints ? skeleton.joints[p].parent : point_joint[p]; a >= 0;
           a = skeleton.joints[a].parent) {
        moment_[a] += (meter.position(f, p) - meter.position(f, a)).squaredNorm();
        if (f == 0) ++moved_points_[a];
      }
    }
  }
  for (double& m : moment_) m /= std::max<std::size_t>(1, sampled);
  return Status::success();
}

// Non-root translations that do not move (to within a small fraction of what the target allows:
// sources print constants with noise in the last digits) are stored once in the header, or not
// at all when they are the skeleton's offset.
void Encoder::classify_slots(double threshold) {
  const motion::Clip& clip = source_.clip;
  const motion::Skeleton& skeleton = source_.skeleton;
  const SkeletonLayout& l = source_.layout;
  const std::size_t F = clip.frame_count;
  const std::size_t slots = clip.translated_joints.size();
  base_.slot_moving.assign(l.other_slots.size(), 0);
  base_.slot_is_offset.assign(l.other_slots.size(), 0);
  base_.slot_constant.assign(l.other_slots.size(), Eigen::Vector3d::Zero());
  std::vector<int> moving_slots;
  for (std::size_t o = 0; o < l.other_slots.size(); ++o) {
    const int slot = l.other_slots[o];
    const Eigen::Vector3d offset = skeleton.joints[l.slot_joint[slot]].offset;
    Eigen::Vector3d lo = F > 0 ? clip.translations[slot] : offset;
    Eigen::Vector3d hi = lo;
    for (std::size_t f = 1; f < F; ++f) {
      lo = lo.cwiseMin(clip.translations[f * slots + slot]);
      hi = hi.cwiseMax(clip.translations[f * slots + slot]);
    }
    const Eigen::Vector3d middle = 0.5 * (lo + hi);
    const bool constant = (hi - lo).maxCoeff() <= 2.0 * threshold;
    base_.slot_moving[o] = constant ? 0 : 1;
    if (!constant) {
      moving_slots.push_back(slot);
    } else if ((middle - offset).cwiseAbs().maxCoeff() + 0.5 * (hi - lo).maxCoeff() <= threshold) {
      base_.slot_is_offset[o] = 1;
      base_.slot_constant[o] = offset;
    } else {
      base_.slot_constant[o] = middle.cast<float>().cast<double>();
    }
  }
  source_.translations.resize(3 * moving_slots.size(), F);
  for (std::size_t f = 0; f < F; ++f) {
    for (std::size_t m = 0; m < moving_slots.size(); ++m) {
      source_.translations.block<3, 1>(3 * m, f) = clip.translations[f * slots + moving_slots[m]];
    }
  }
}

// Truncates the model to k components and sets the steps for `multiplier`.
Params Encoder::params_for(PgaVariant variant, int k, bool residuals, const ErrorTarget& target,
                           double multiplier) const {
  Params p = base_;
  p.variant = variant;
  p.dropped_levels = dropped_;
  const int n = static_cast<int>(source_.layout.governed.size());
  set_model(p, base_.quantised.truncated(k), source_.layout.governed);
  const double root_reach = std::max(reach_.empty() ? 1.0 : reach_[0], 1e-9);
  if (target.kind == ErrorTargetKind::kDistortion && residuals) {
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
    // once per encode in run().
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

Trial Encoder::trial(const Params& p, int zstd_level, bool want_blocks, bool keep_base,
                     DetailChoice* choice) const {
  Trial out;
  const SkeletonLayout& l = source_.layout;
  const motion::Skeleton& skeleton = source_.skeleton;
  const std::size_t F = p.frame_count;
  motion::Clip& decoded = out.decoded;
  decoded.frame_time_s = p.frame_time_s;
  decoded.joint_count = skeleton.joint_count();
  decoded.translated_joints = source_.clip.translated_joints;
  decoded.resize(F);
  const Assembler assembler(skeleton, l, p);
  const std::vector<StreamLayout> streams = streams_of(p, l);
  const int k = p.k();
  const std::vector<double> coefficient_steps(k, p.coefficient_step);
  const std::vector<double> target_steps(3 * l.targets.size(), p.target_step);
  const std::vector<double> translation_steps(source_.translations.rows(), p.translation_step);
  const std::vector<double> position_steps(3, p.root_position_step);
  const std::vector<double>& residual_steps = p.residual_steps;

  for (std::size_t first = 0; first < F; first += p.block_frames) {
    const std::size_t n = std::min<std::size_t>(p.block_frames, F - first);
    const auto cols = [&](const Eigen::MatrixXd& m) { return m.middleCols(first, n); };
    BlockSignals s;
    std::vector<std::vector<std::int32_t>> symbols(kStreamKinds);
    // A step so small that a symbol leaves int32 fails the pyramid: the trial then fails.
    bool failed = false;
    auto code_rows = [&](StreamId id, const Eigen::MatrixXd& samples,
                         const std::vector<double>& steps, Eigen::MatrixXd& recon,
                         const math::DetailChooser& choose = {}) {
      math::QuantisedPyramid q;
      Eigen::MatrixXd r;
      if (!math::encode_closed_loop(normalised(samples, steps),
                                    unit_quantisation(n, 1.0, p.dropped_levels), choose, &q, &r)) {
        failed = true;
        r = Eigen::MatrixXd::Zero(samples.rows(), samples.cols());
      }
      denormalise(r, steps);
      recon = std::move(r);
      append_symbols(q, id == kResiduals, symbols[id]);
    };
    // Root: position then orientation.
    Eigen::MatrixXd root(3, n);
    for (std::size_t i = 0; i < n; ++i) root.col(i) = source_.root_position[first + i];
    math::DetailChooser choose_position;
    if (choice && l.root_slot >= 0) {
      choose_position = [&, first](int level, std::size_t i, const Eigen::VectorXd& prediction,
                                   Eigen::Ref<const Eigen::VectorXd> value,
                                   std::span<std::int32_t> symbols) {
        if (level <= choice->levels) {
          choose_root_position_details(*choice, p.root_position_step, first + i, prediction, value,
                                       symbols);
        }
      };
    }
    code_rows(kRoot, root, position_steps, s.root_position, choose_position);
    {
      math::RotationDetailChooser choose;
      if (choice) {
        choose = [&, first](int level, std::size_t i, const Eigen::Quaterniond& prediction,
                            const Eigen::Quaterniond& value, std::span<std::int32_t> symbols) {
          if (level <= choice->levels) {
            choose_root_details(*choice, p.root_rotation_step, first + i, prediction, value,
                                symbols);
          }
        };
      }
      math::QuantisedPyramid q;
      if (!math::encode_closed_loop(std::span(source_.root_rotation).subspan(first, n),
                                    unit_quantisation(n, p.root_rotation_step, p.dropped_levels),
                                    choose, &q, &s.root_rotation)) {
        failed = true;
      }
      append_symbols(q, false, symbols[kRoot]);
    }
    if (k > 0 && p.variant == PgaVariant::kCoefficients) {
      code_rows(kCoefficients, cols(source_.coefficients).topRows(k), coefficient_steps,
                s.coefficients);
    }
    if (k > 0 && p.variant == PgaVariant::kIk)
      code_rows(kEndJoints, cols(source_.targets), target_steps, s.targets);
    if (source_.translations.rows() > 0)
      code_rows(kTranslations, cols(source_.translations), translation_steps, s.translations);
    if (failed) {
      out.stats.max_err = out.stats.metric_max_err = out.stats.d =
          std::numeric_limits<double>::infinity();
      return out;
    }
    assembler.base(s, n, decoded, first);
    if (keep_base) {
      const std::size_t J = skeleton.joint_count();
      out.base_rotations.insert(out.base_rotations.end(), decoded.frame_rotations(first),
                                decoded.frame_rotations(first) + n * J);
    }
    if (p.residuals && !l.governed.empty()) {
      Eigen::MatrixXd residual(3 * l.governed.size(), n);
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Quaterniond* base = decoded.frame_rotations(first + i);
        const Eigen::Quaterniond* original = source_.clip.frame_rotations(first + i);
        for (std::size_t g = 0; g < l.governed.size(); ++g) {
          const int j = l.governed[g];
          residual.block<3, 1>(3 * g, i) = math::so3_log_at(base[j], original[j]);
        }
      }
      math::DetailChooser choose;
      if (choice) {
        choose = [&, first](int level, std::size_t i, const Eigen::VectorXd& prediction,
                            Eigen::Ref<const Eigen::VectorXd> value,
                            std::span<std::int32_t> symbols) {
          if (level <= choice->levels && !choice->missed) {
            choose_frame_details(*choice, residual_steps, first + i, prediction, value, decoded,
                                 symbols);
          }
        };
      }
      code_rows(kResiduals, residual, residual_steps, s.residuals, choose);
      if (failed || (choice && choice->missed)) {
        out.stats.max_err = out.stats.metric_max_err = out.stats.d =
            std::numeric_limits<double>::infinity();
        return out;
      }
      assembler.add_residuals(s, n, decoded, first);
    }
    assembler.project_subsets(n, decoded, first);
    if (!want_blocks && zstd_level <= 0) continue;
    const auto at = static_cast<std::uint32_t>(frame_offset_ + first);
    Bytes blob = write_block(at, static_cast<std::uint32_t>(n), streams, symbols, zstd_level,
                             p.dropped_levels, zstd_level >= options_.zstd_level);
    out.bytes += blob.size();
    if (want_blocks) {
      out.blocks.push_back(
          {std::string(kPgaBlockStream), at, static_cast<std::uint32_t>(n), std::move(blob)});
    }
  }
  out.stats = source_.meter->measure(decoded);
  return out;
}

// Multipliers 2^-19 to 2^11 of the bound's steps, then 6 bisections.
constexpr MultiplierSchedule kRateSearch{11, 19, 6, true};

std::optional<double> Encoder::search(PgaVariant variant, int k, bool residuals,
                                      const ErrorTarget& target) const {
  return search_multiplier(kRateSearch, [&](double m) {
    return passes(trial(params_for(variant, k, residuals, target, m), 0, false).stats, target);
  });
}

// The bound's steps under one common multiplier leave slack: on most joints the actual error
// falls well short of the share the bound gave it, and a rotation about a bone's own axis
// moves the points below it less than one across it. Each rotation step (the root's, and each
// axis of every governed joint's residual) is raised in turns, by an octave, then by half as
// much after each miss down to an eighth of an octave, for as long as every frame stays within
// the tolerance and its axis still codes some non-zero symbol. A joint's decoded rotations
// depend on its own steps only (the residual pyramid codes each component alone), so each try
// re-quantises one joint and measures only the points below it (motion/error_probe.h).
void Encoder::refine_rotation_steps(Params& p, const ErrorTarget& target) const {
  if (target.kind != ErrorTargetKind::kTolerance || !p.residuals) return;
  const Trial start = trial(p, 0, false, true);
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
  // Every governed joint's residuals about the base, as trial() computes them.
  Eigen::MatrixXd residuals(3 * l.governed.size(), F);
  for (std::size_t f = 0; f < F; ++f) {
    for (std::size_t g = 0; g < l.governed.size(); ++g) {
      const int j = l.governed[g];
      residuals.block<3, 1>(3 * g, f) =
          math::so3_log_at(start.base_rotations[f * J + j], original.frame_rotations(f)[j]);
    }
  }
  // Governed joint g's decoded rotations with its residual axes at `steps`.
  auto decode_joint = [&](std::size_t g, const std::vector<double>& steps, int axis) {
    const int joint = l.governed[g];
    const motion::RotationOrder order = skeleton.rotation_order(joint);
    const bool subset = order.count == 1 || order.count == 2;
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
        const Eigen::Quaterniond r = start.base_rotations[(first + i) * J + joint] *
                                     math::so3_exp(Eigen::Vector3d(recon.col(i)));
        rotations[first + i] = subset ? Assembler::expressible(order, r) : r;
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
      if (u < 0) {
        const double step = stored(p.root_rotation_step * eighth_octaves(raise[t]));
        within = decode_root(step) && probe.within(0, rotations, target.value);
        if (within) p.root_rotation_step = step;
      } else {
        const std::size_t g = static_cast<std::size_t>(u) / 3;
        const int exponent = p.residual_exponents[u] + raise[t];
        if (exponent <= static_cast<int>(kMaxResidualExponent)) {
          for (int a = 0; a < 3; ++a) steps[a] = p.residual_steps[3 * g + a];
          steps[u % 3] = residual_step(p.residual_base, exponent);
          within =
              decode_joint(g, steps, u % 3) && probe.within(l.governed[g], rotations, target.value);
          if (within) {
            p.residual_exponents[u] = exponent;
            p.residual_steps[u] = steps[u % 3];
          }
        }
      }
      if (within) {
        probe.set(u < 0 ? 0 : l.governed[static_cast<std::size_t>(u) / 3], rotations);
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

Result<SegmentEncoding> Encoder::run(const ErrorTarget& clip_target, double reference_spread) {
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
  tolerance_steps_ = tolerance_steps(source_.skeleton, source_.clip, tolerance, shell);
  // Per joint, the bound's rotation step in tangent form: a rotation vector quantised with
  // step s per component errs by at most sqrt(3) s / 2, as an Euler triple of step s / sqrt(3).
  // A joint whose rotation moves no measured point keeps a fixed step (not scaled).
  const motion::Skeleton& s = source_.skeleton;
  const double to_rad = std::numbers::pi / 180.0;
  rotation_step_.assign(s.joint_count(), std::numeric_limits<double>::infinity());
  rotation_scalable_.assign(s.joint_count(), false);
  min_position_step_ = std::numeric_limits<double>::infinity();
  for (int j = 0, c = 0; j < s.joint_count(); ++j) {
    for (motion::ChannelType type : s.joints[j].channels) {
      if (motion::is_rotation(type)) {
        rotation_step_[j] = std::min(rotation_step_[j], tolerance_steps_.step[c]);
        rotation_scalable_[j] = rotation_scalable_[j] || tolerance_steps_.scalable[c];
      } else {
        min_position_step_ = std::min(min_position_step_, tolerance_steps_.step[c]);
      }
      ++c;
    }
    rotation_step_[j] = std::isfinite(rotation_step_[j])
                            ? rotation_step_[j] * to_rad * std::sqrt(3.0)
                            : kFreeRotationStepDeg * to_rad;
  }
  if (!std::isfinite(min_position_step_)) min_position_step_ = tolerance;
  classify_slots(0.01 * tolerance);
  // Candidates: (variant, k, residuals). A tolerance needs residuals; a distortion target tries
  // the model alone at each k, and with residuals where the model alone falls short.
  const int K = base_.k();
  struct Candidate {
    PgaVariant variant;
    int k;
    bool residuals;
  };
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
    for (int k : ks) candidates.push_back({v, k, target.kind == ErrorTargetKind::kTolerance});
    if (target.kind == ErrorTargetKind::kDistortion) {
      candidates.push_back({v, 0, true});
      if (K > 0) candidates.push_back({v, std::min(K, 8), true});
    }
  }
  std::optional<Params> chosen;
  std::optional<Candidate> chosen_candidate;
  std::size_t best_bytes = std::numeric_limits<std::size_t>::max();
  // The smallest encoding of a candidate at the current dropped_ levels; true if it won.
  auto try_candidate = [&](const Candidate& c) {
    const std::optional<double> found = search(c.variant, c.k, c.residuals, target);
    if (!found) return false;
    const Params p = params_for(c.variant, c.k, c.residuals, target, *found);
    const Trial sized = trial(p, options_.search_zstd_level, false);
    const std::size_t bytes = sized.bytes + segment_bytes(p) + model_bytes(c.k);
    if (bytes >= best_bytes || !passes(sized.stats, target)) return false;
    best_bytes = bytes;
    chosen = p;
    chosen_candidate = c;
    return true;
  };
  dropped_ = 0;
  for (const Candidate& c : candidates) {
    if (c.variant == PgaVariant::kIk && c.k == 0) continue;
    try_candidate(c);
  }
  // Under a distortion target, the paper omits the finest levels of detail: try dropping 1, 2,
  // 3 levels of the best candidate while that keeps shrinking it (a tolerance bounds every
  // frame, which interpolated samples cannot promise, so it keeps all levels).
  if (chosen_candidate && target.kind == ErrorTargetKind::kDistortion) {
    for (dropped_ = 1; dropped_ <= options_.max_dropped_levels; ++dropped_) {
      if (!try_candidate(*chosen_candidate)) break;
    }
  }
  if (!chosen) {
    return make_error(ErrorCode::kToleranceMissed, "pga: no setting meets " + target.describe());
  }
  Trial final_trial = trial(*chosen, options_.zstd_level, true);
  if (!passes(final_trial.stats, target)) {
    return make_error(ErrorCode::kToleranceMissed,
                      "pga: the final encoding misses " + target.describe());
  }
  SegmentEncoding out;
  out.params = *chosen;
  out.blocks = std::move(final_trial.blocks);
  out.decoded = std::move(final_trial.decoded);
  out.model_bytes = model_bytes(chosen->k());
  out.bytes = final_trial.bytes + segment_bytes(*chosen) + out.model_bytes;
  out.variant = describe_variant(*chosen);
  return out;
}

SegmentEncoding Encoder::refined(SegmentEncoding e, const ErrorTarget& target) const {
  if (target.kind != ErrorTargetKind::kTolerance) return e;
  if (options_.refine_steps) {
    Params p = e.params;
    refine_rotation_steps(p, target);
    Trial t = trial(p, options_.zstd_level, true);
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
                        {}};
    Trial chosen = trial(e.params, options_.zstd_level, true, false, &choice);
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
      w[i % 3] += exact(i) > w[i % 3] ? 1 : -1;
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
  const motion::Skeleton& skeleton = source_.skeleton;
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
    const Eigen::Quaterniond q = base[j] * math::so3_exp(r);
    const motion::RotationOrder order = skeleton.rotation_order(j);
    return order.count == 1 || order.count == 2 ? Assembler::expressible(order, q) : q;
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

// Mean squared tangent-space distance of the poses from the model's subspace (a sample of
// frames): how well a model explains a segment, to pick which stored model to try.
double fit_error(const math::PgaModel& model, const motion::Clip& clip) {
  const std::size_t F = clip.frame_count;
  if (F == 0 || model.joint_count() == 0) return 0.0;
  const std::size_t stride = std::max<std::size_t>(1, F / 128);
  Eigen::VectorXd x(model.tangent_dimension());
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t f = 0; f < F; f += stride, ++count) {
    math::pga_log_map(model, clip.frame_rotations(f), x);
    if (model.component_count() > 0) {
      const Eigen::VectorXd t = model.directions.transpose() * x;
      x -= model.directions * t;
    }
    sum += x.squaredNorm();
  }
  return sum / static_cast<double>(count);
}

void copy_frames(const motion::Clip& from, std::size_t from_first, std::size_t n, motion::Clip& to,
                 std::size_t to_first) {
  const std::size_t joints = from.joint_count;
  const std::size_t slots = from.translated_joints.size();
  std::copy_n(from.rotations.begin() + from_first * joints, n * joints,
              to.rotations.begin() + to_first * joints);
  std::copy_n(from.translations.begin() + from_first * slots, n * slots,
              to.translations.begin() + to_first * slots);
}

// Decodes frames [a, b) of segment p (frame numbers relative to the segment) into `out` at
// `out_first`.
Status decode_segment(const motion::Skeleton& skeleton, const SkeletonLayout& l, const Params& p,
                      std::span<const BlockRef> blocks, std::size_t a, std::size_t b,
                      motion::Clip& out, std::size_t out_first) {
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
  motion::Clip decoded;
  decoded.frame_time_s = p.frame_time_s;
  decoded.joint_count = skeleton.joint_count();
  decoded.translated_joints = skeleton.translated_joints();
  decoded.resize(block_end - block_first);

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
    MOCARC_RETURN_IF_ERROR(block_symbols(blocks, at, n, streams, p.dropped_levels, symbols));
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
    assembler.base(s, n, decoded, bf - block_first);
    assembler.add_residuals(s, n, decoded, bf - block_first);
    assembler.project_subsets(n, decoded, bf - block_first);
  }
  copy_frames(decoded, a - block_first, b - a, out, out_first);
  return Status::success();
}

}  // namespace

Status PgaOptions::validate() const {
  auto bad = [](const std::string& what) {
    return make_error(ErrorCode::kUsage, "pga options: " + what);
  };
  auto check_components = [&](const std::vector<int>& list, int least, const char* name) -> Status {
    if (list.empty()) return bad(std::string(name) + " is empty");
    for (int k : list) {
      if (k < least || k > kMaxComponents)
        return bad(std::string(name) + " holds " + std::to_string(k) + ", outside " +
                   std::to_string(least) + ".." + std::to_string(kMaxComponents));
    }
    return Status::success();
  };
  MOCARC_RETURN_IF_ERROR(check_components(candidate_components, 1, "candidate_components"));
  MOCARC_RETURN_IF_ERROR(check_components(tolerance_components, 0, "tolerance_components"));
  auto in_range = [&](int v, int low, int high, const char* name) -> Status {
    if (v < low || v > high)
      return bad(std::string(name) + " " + std::to_string(v) + " is outside " +
                 std::to_string(low) + ".." + std::to_string(high));
    return Status::success();
  };
  MOCARC_RETURN_IF_ERROR(in_range(max_dropped_levels, 0, kMaxPyramidLevels, "max_dropped_levels"));
  MOCARC_RETURN_IF_ERROR(in_range(zstd_level, 1, 22, "zstd_level"));
  MOCARC_RETURN_IF_ERROR(in_range(search_zstd_level, 1, 22, "search_zstd_level"));
  MOCARC_RETURN_IF_ERROR(
      in_range(chosen_detail_levels, 0, kMaxPyramidLevels, "chosen_detail_levels"));
  MOCARC_RETURN_IF_ERROR(in_range(detail_choice_rounds, 1, 64, "detail_choice_rounds"));
  if (max_block_frames < 16 || max_block_frames > kMaxBlockFrames)
    return bad("max_block_frames " + std::to_string(max_block_frames) + " is outside 16.." +
               std::to_string(kMaxBlockFrames));
  if (!(block_seconds > 0.0) || !std::isfinite(block_seconds))
    return bad("block_seconds must be a finite number > 0");
  if (!(new_model_weight >= 0.0 && new_model_weight <= 1.0))
    return bad("new_model_weight must be within 0..1");
  const SegmentationOptions& g = segmentation;
  for (double v : {g.min_seconds, g.max_seconds, g.sample_hz, g.explained, g.sigmas})
    if (!(v > 0.0) || !std::isfinite(v)) return bad("segmentation settings must be finite and > 0");
  if (g.min_seconds > g.max_seconds) return bad("segmentation min_seconds is past max_seconds");
  if (g.explained > 1.0) return bad("segmentation explained is a share, at most 1");
  return Status::success();
}

Result<EncodedClip> PgaCodec::encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                     const ErrorTarget& target,
                                     const EncodeContext& context) const {
  MOCARC_RETURN_IF_ERROR(options_.validate());
  MOCARC_RETURN_IF_ERROR(target.validate());
  if (clip.joint_count != skeleton.joint_count() ||
      clip.translated_joints != skeleton.translated_joints() ||
      clip.rotations.size() != clip.frame_count * clip.joint_count ||
      clip.translations.size() != clip.frame_count * clip.translated_joints.size()) {
    return make_error(ErrorCode::kInvalidInput, "pga: the clip does not match its skeleton");
  }
  MOCARC_RETURN_IF_ERROR(
      check_euler_anchors(skeleton, clip.frame_count, clip.euler_anchors, "pga encoder"));
  const SkeletonLayout l = layout_of(skeleton);
  const std::string topology = topology_hash(skeleton);
  const std::size_t F = clip.frame_count;
  std::vector<FrameSpan> spans;
  if (F > 0) {
    spans = options_.segment ? segment_motion(skeleton, clip, options_.segmentation)
                             : std::vector<FrameSpan>{{0, F}};
  }
  // Segments meet a distortion target relative to the whole clip's spread.
  const double reference_spread = target.kind == ErrorTargetKind::kDistortion && spans.size() > 1
                                      ? motion::ErrorMeter(skeleton, clip).rms_spread()
                                      : 0.0;
  // Models to try: those offered for this topology, then those this clip's segments make.
  std::vector<std::shared_ptr<const SharedPoseModel>> offered;
  for (const auto& m : context.shared_models) {
    if (m && m->topology_hash == topology &&
        m->quantised.joint_count() == static_cast<int>(l.governed.size()))
      offered.push_back(m);
  }
  const std::size_t offered_count = offered.size();

  EncodedClip out;
  out.codec = "pga";
  Header header;
  header.frame_count = static_cast<std::uint32_t>(F);
  header.frame_time_s = clip.frame_time_s;
  header.euler_anchors = clip.euler_anchors;
  motion::Clip decoded;
  decoded.frame_time_s = clip.frame_time_s;
  decoded.joint_count = clip.joint_count;
  decoded.translated_joints = clip.translated_joints;
  decoded.resize(F);
  auto model_index = [&](const std::shared_ptr<const SharedPoseModel>& m, bool reused) {
    for (std::size_t i = 0; i < out.models.size(); ++i) {
      if (out.models[i].content_hash == m->content_hash) return static_cast<int>(i);
    }
    out.models.push_back(
        {m->content_hash, topology, m->quantised.component_count(), reused, m->blob});
    header.model_hashes.push_back(m->content_hash);
    return static_cast<int>(out.models.size() - 1);
  };
  std::size_t largest = 0;
  for (const FrameSpan& span : spans) {
    const motion::Clip segment = spans.size() == 1 ? clip : clip.slice(span.first, span.count);
    const auto at = static_cast<std::uint32_t>(span.first);
    Encoder own_encoder(skeleton, segment, options_, nullptr, at);
    Result<SegmentEncoding> own = own_encoder.run(target, reference_spread);
    // The stored models that best explain the segment with as many components as its own
    // encoding uses, each encoded with; the cheapest is kept if it costs less than the
    // segment's own model with it.
    std::vector<std::pair<double, std::shared_ptr<const SharedPoseModel>>> ranked;
    if (!l.governed.empty()) {
      const int k_own = own ? own->params.k() : 0;
      for (const auto& m : offered) {
        const int k = std::min(k_own, m->quantised.component_count());
        ranked.emplace_back(fit_error(m->quantised.truncated(k).dequantise(l.governed), segment),
                            m);
      }
      const std::size_t keep = std::min<std::size_t>(ranked.size(), options_.shared_model_trials);
      std::partial_sort(ranked.begin(), ranked.begin() + keep, ranked.end(),
                        [](const auto& a, const auto& b) { return a.first < b.first; });
      ranked.resize(keep);
    }
    std::shared_ptr<const SharedPoseModel> best;
    std::optional<SegmentEncoding> shared;
    std::optional<Encoder> shared_encoder;
    for (const auto& [fit, m] : ranked) {
      Encoder candidate(skeleton, segment, options_, &m->quantised, at);
      Result<SegmentEncoding> e = candidate.run(target, reference_spread);
      if (e && (!shared || e->bytes < shared->bytes)) {
        shared = std::move(*e);
        shared_encoder.emplace(std::move(candidate));
        best = m;
      }
    }
    // A new model will be offered to later segments too: it is charged at a weight.
    const auto own_cost = [&] {
      return static_cast<double>(own->bytes) -
             (1.0 - options_.new_model_weight) * static_cast<double>(own->model_bytes);
    };
    const bool use_shared = shared && (!own || static_cast<double>(shared->bytes) <= own_cost());
    if (!use_shared && !own) return own.error();
    SegmentEncoding chosen = use_shared ? shared_encoder->refined(std::move(*shared), target)
                                        : own_encoder.refined(std::move(*own), target);
    int index = -1;
    if (use_shared) {
      const bool made_here =
          std::find(offered.begin() + offered_count, offered.end(), best) != offered.end();
      index = model_index(best, !made_here);
    } else if (!l.governed.empty()) {
      // Stored with the components this segment uses (docs/codec.md, Design decisions: Offered
      // models).
      auto made = make_shared_pose_model(write_pose_model(chosen.params.quantised), topology);
      if (!made) return made.error();
      offered.push_back(*made);
      index = model_index(*made, false);
    }
    chosen.params.model_index = index;
    out.segments.push_back({at, static_cast<std::uint32_t>(span.count), index, chosen.variant});
    if (span.count >= spans[largest].count) largest = out.segments.size() - 1;
    copy_frames(chosen.decoded, 0, span.count, decoded, span.first);
    for (EncodedBlock& b : chosen.blocks) out.blocks.push_back(std::move(b));
    header.segments.push_back(std::move(chosen.params));
  }
  if (!out.segments.empty()) {
    out.variant = out.segments[largest].variant;
    if (out.segments.size() > 1)
      out.variant = std::to_string(out.segments.size()) + " segments, " + out.variant;
  }
  out.header = write_header(header, skeleton);
  out.euler_anchor_bytes = euler_anchors_bytes(skeleton, header.euler_anchors);
  out.achieved = motion::measure_error(
      skeleton, clip, decoded, target.frame_tolerance() > 0.0 ? target.shell_distance : 0.0);
  return out;
}

Result<motion::Clip> PgaCodec::decode(const motion::Skeleton& skeleton, ByteView header,
                                      std::span<const ModelRef> models,
                                      std::span<const BlockRef> blocks, std::size_t total_frames,
                                      std::size_t first, std::size_t count) const {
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
  for (const Params& p : h->segments) {
    const std::size_t a = std::max<std::size_t>(first, p.first_frame);
    const std::size_t b = std::min<std::size_t>(first + count, p.first_frame + p.frame_count);
    if (a >= b) continue;
    MOCARC_RETURN_IF_ERROR(decode_segment(skeleton, l, p, blocks, a - p.first_frame,
                                          b - p.first_frame, out, a - first));
  }
  out.euler_anchors =
      motion::anchors_of_range(h->euler_anchors, skeleton.joint_count(), first, count);
  return out;
}

Result<PgaStats> PgaCodec::inspect(ByteView header) {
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

Result<std::vector<StreamBytes>> PgaCodec::block_stream_bytes(ByteView block) {
  auto opened = open_current(block, BlobKind::kPgaBlock, "pga block");
  if (!opened) return opened.error();
  ByteReader r(opened->payload, "pga block");
  std::vector<StreamBytes> out;
  std::uint64_t first = 0, count = 0;
  std::uint8_t mask = 0;
  if (!r.varint(first) || !r.varint(count) || !r.u8(mask)) return r.error();
  out.push_back({"framing", kBlobHeaderBytes + r.position()});
  for (int id = 0; id < kStreamKinds; ++id) {
    if (!(mask & (1u << id))) continue;
    const std::size_t start = r.position();
    MOCARC_RETURN_IF_ERROR(skip_section(r));
    out.push_back({kStreamNames[id], r.position() - start});
  }
  if (!r.at_end()) return corrupt("trailing bytes in a block");
  return out;
}

}  // namespace mocarc::codec
