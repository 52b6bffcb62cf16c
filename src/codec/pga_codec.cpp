// The PGA codec (pga_codec.h): its facade. It cuts a clip into segments, offers each the stored
// models that fit it best beside a model of its own, and keeps the cheaper; the stages live in
// pga/ (pga/README.md).
#include "codec/pga_codec.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "codec/euler_anchor_section.h"
#include "codec/pga/blocks.h"
#include "codec/pga/decoder.h"
#include "codec/pga/encoder.h"
#include "codec/pga/format.h"
#include "codec/pga/header.h"
#include "codec/pga/layout.h"
#include "codec/pose_model.h"
#include "codec/segmentation.h"
#include "math/pga.h"
#include "motion/metrics.h"

namespace mocarc::codec {

namespace {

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

// How the offered models are searched (docs/codec.md, Design decisions: Offered models).
constexpr pga::Encoder::NearSearch kBestFitSearch{3.0, 3};
constexpr pga::Encoder::NearSearch kNextFitSearch{1.5, 1};

}  // namespace

Status PgaOptions::validate() const {
  auto bad = [](const std::string& what) {
    return make_error(ErrorCode::kUsage, "pga options: " + what);
  };
  auto check_components = [&](const std::vector<int>& list, int least, const char* name) -> Status {
    if (list.empty()) return bad(std::string(name) + " is empty");
    for (int k : list) {
      if (k < least || k > pga::kMaxComponents)
        return bad(std::string(name) + " holds " + std::to_string(k) + ", outside " +
                   std::to_string(least) + ".." + std::to_string(pga::kMaxComponents));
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
  MOCARC_RETURN_IF_ERROR(
      in_range(max_dropped_levels, 0, pga::kMaxPyramidLevels, "max_dropped_levels"));
  MOCARC_RETURN_IF_ERROR(in_range(zstd_level, 1, 22, "zstd_level"));
  MOCARC_RETURN_IF_ERROR(in_range(search_zstd_level, 1, 22, "search_zstd_level"));
  MOCARC_RETURN_IF_ERROR(
      in_range(chosen_detail_levels, 0, pga::kMaxPyramidLevels, "chosen_detail_levels"));
  MOCARC_RETURN_IF_ERROR(in_range(detail_choice_rounds, 1, 64, "detail_choice_rounds"));
  if (max_block_frames < 16 || max_block_frames > pga::kMaxBlockFrames)
    return bad("max_block_frames " + std::to_string(max_block_frames) + " is outside 16.." +
               std::to_string(pga::kMaxBlockFrames));
  if (!(block_seconds > 0.0) || !std::isfinite(block_seconds))
    return bad("block_seconds must be a finite number > 0");
  if (!(new_model_weight >= 0.0 && new_model_weight <= 1.0))
    return bad("new_model_weight must be within 0..1");
  if (!(shared_model_fit_ratio >= 1.0 && std::isfinite(shared_model_fit_ratio)))
    return bad("shared_model_fit_ratio must be 1 or more");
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
  const pga::SkeletonLayout l = pga::layout_of(skeleton);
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
  pga::Header header;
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
    pga::Encoder own_encoder(skeleton, segment, options_, nullptr, at);
    Result<pga::SegmentEncoding> own = own_encoder.run(target, reference_spread);
    // The stored models that best explain the segment with as many components as its own
    // encoding uses (by fit_error, without encoding), each encoded with near the choices of its
    // own encoding; the cheapest is kept if it costs less than the segment's own model.
    std::vector<std::pair<double, std::shared_ptr<const SharedPoseModel>>> ranked;
    if (!l.governed.empty()) {
      const int k_own = own ? own->params.k() : 0;
      for (const auto& m : offered) {
        const int k = std::min(k_own, m->quantised.component_count());
        ranked.emplace_back(fit_error(m->quantised.truncated(k).dequantise(l.governed), segment),
                            m);
      }
      // At k = 0 the models differ only in their mean pose: a second one is not worth its search
      // (docs/codec.md, Design decisions: Offered models).
      const std::size_t trials = k_own == 0 ? std::min<std::size_t>(1, options_.shared_model_trials)
                                            : options_.shared_model_trials;
      const std::size_t keep = std::min<std::size_t>(ranked.size(), trials);
      std::partial_sort(ranked.begin(), ranked.begin() + keep, ranked.end(),
                        [](const auto& a, const auto& b) { return a.first < b.first; });
      ranked.resize(keep);
      while (ranked.size() > 1 &&
             ranked.back().first > options_.shared_model_fit_ratio * ranked.front().first)
        ranked.pop_back();
    }
    std::shared_ptr<const SharedPoseModel> best;
    std::optional<pga::SegmentEncoding> shared;
    std::optional<pga::Encoder> shared_encoder;
    for (std::size_t r = 0; r < ranked.size(); ++r) {
      const std::shared_ptr<const SharedPoseModel>& m = ranked[r].second;
      pga::Encoder candidate(skeleton, segment, options_, &m->quantised, at);
      // The best fit gets the wider search; the next a narrower one.
      Result<pga::SegmentEncoding> e =
          own ? candidate.run_like(*own, r == 0 ? kBestFitSearch : kNextFitSearch, target,
                                   reference_spread)
              : candidate.run(target, reference_spread);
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
    pga::SegmentEncoding chosen = use_shared ? shared_encoder->refined(std::move(*shared), target)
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
    pga::copy_frames(chosen.decoded, 0, span.count, decoded, span.first);
    for (EncodedBlock& b : chosen.blocks) out.blocks.push_back(std::move(b));
    header.segments.push_back(std::move(chosen.params));
  }
  if (!out.segments.empty()) {
    out.variant = out.segments[largest].variant;
    if (out.segments.size() > 1)
      out.variant = std::to_string(out.segments.size()) + " segments, " + out.variant;
  }
  out.header = pga::write_header(header, skeleton);
  out.euler_anchor_bytes = euler_anchors_bytes(skeleton, header.euler_anchors);
  out.achieved = motion::measure_error(
      skeleton, clip, decoded, target.frame_tolerance() > 0.0 ? target.shell_distance : 0.0);
  return out;
}

Result<motion::Clip> PgaCodec::decode(const motion::Skeleton& skeleton, ByteView header,
                                      std::span<const ModelRef> models,
                                      std::span<const BlockRef> blocks, std::size_t total_frames,
                                      std::size_t first, std::size_t count) const {
  return pga::decode_clip(skeleton, header, models, blocks, total_frames, first, count);
}

Result<PgaStats> PgaCodec::inspect(ByteView header) { return pga::inspect_header(header); }

Result<std::vector<StreamBytes>> PgaCodec::block_stream_bytes(ByteView block) {
  return pga::block_stream_bytes(block);
}

}  // namespace mocarc::codec
