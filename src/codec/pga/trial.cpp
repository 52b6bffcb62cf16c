// One trial encoding (pga/trial.h): every stream coded closed-loop block by block, and the
// segment decoded as the decoder does.
#include "codec/pga/encoder.h"

#include <algorithm>
#include <limits>

#include "codec/pga/assembler.h"
#include "codec/pga/blocks.h"
#include "codec/pga/pyramid_symbols.h"
#include "codec/pga/streams.h"
#include "math/pyramid.h"
#include "math/so3.h"

namespace mocarc::codec::pga {

Trial Encoder::trial(const TrialRequest& request) const {
  const Params& p = request.params;
  DetailChoice* const choice = request.detail;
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
    // Under compensation the root's symbols stay rounded: every joint below would compensate
    // a move of its rotation, at a cost the choice does not see, and measured, choosing its
    // position saved nothing either (docs/codec.md, Design decisions: Each joint coded under its
    // decoded parent).
    const bool choose_root = choice && !request.compensated;
    if (choose_root && l.root_slot >= 0) {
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
      if (choose_root) {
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
    if (request.keep_base) {
      const std::size_t J = skeleton.joint_count();
      out.base_rotations.insert(out.base_rotations.end(), decoded.frame_rotations(first),
                                decoded.frame_rotations(first) + n * J);
    }
    if (p.residuals && !l.governed.empty()) {
      if (request.compensated) {
        // Coded joint by joint, then, with a choice, again as one pyramid, the chooser rounding
        // each joint's symbols from its exact value under its parent as chosen (frames of the
        // levels not chosen keep the values of the first coding).
        Eigen::MatrixXd wanted;
        math::QuantisedPyramid pyramid;
        failed = !code_compensated_residuals(p, first, n, decoded, wanted, s.residuals, pyramid);
        if (!failed && !choice) append_symbols(pyramid, true, symbols[kResiduals]);
        if (!failed && choice) {
          const math::DetailChooser choose =
              [&, first](int level, std::size_t i, const Eigen::VectorXd& prediction,
                         Eigen::Ref<const Eigen::VectorXd>, std::span<std::int32_t> symbols) {
                if (level <= choice->levels && !choice->missed) {
                  choose_compensated_frame(*choice, residual_steps, first + i, prediction, decoded,
                                           symbols);
                }
              };
          code_rows(kResiduals, wanted, residual_steps, s.residuals, choose);
        }
      } else {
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
      }
      if (failed || (choice && choice->missed)) {
        out.stats.max_err = out.stats.metric_max_err = out.stats.d =
            std::numeric_limits<double>::infinity();
        return out;
      }
      assembler.add_residuals(s, n, decoded, first);
    }
    assembler.project_subsets(n, decoded, first);
    if (!request.want_blocks && request.zstd_level <= 0) continue;
    const auto at = static_cast<std::uint32_t>(frame_offset_ + first);
    Bytes blob = write_block(at, static_cast<std::uint32_t>(n), streams, symbols,
                             request.zstd_level, p.dropped_levels,
                             request.zstd_level >= options_.zstd_level ? &plans_ : nullptr);
    out.bytes += blob.size();
    if (request.want_blocks) {
      out.blocks.push_back(
          {std::string(kPgaBlockStream), at, static_cast<std::uint32_t>(n), std::move(blob)});
    }
  }
  out.stats = source_.meter->measure(decoded);
  return out;
}

}  // namespace mocarc::codec::pga
