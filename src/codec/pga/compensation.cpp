// Residuals coded joint by joint under each joint's decoded parent (pga/encoder.h; docs/codec.md,
// Design decisions: Each joint coded under its decoded parent). An encoder's choice only: the
// decoder adds each residual to its joint's base rotation as before.
#include <algorithm>

#include "codec/pga/assembler.h"
#include "codec/pga/encoder.h"
#include "codec/pga/pyramid_symbols.h"
#include "math/pyramid.h"
#include "math/so3.h"

namespace mocarc::codec::pga {

namespace {

// Whether joint j's decoded rotation is projected onto what its one or two channels express.
bool is_subset(const motion::RotationOrder& order) { return order.count == 1 || order.count == 2; }

// The per-joint pyramids (3 components each, governed order) as the one pyramid of every
// governed joint's components that the residual stream lays out: the rows of a vector pyramid
// are coded independently, so the symbols are those of the whole.
math::QuantisedPyramid joined(const std::vector<math::QuantisedPyramid>& joints) {
  math::QuantisedPyramid all;
  const std::size_t G = joints.size();
  all.rotations = false;
  all.dimension = static_cast<int>(3 * G);
  all.sample_count = joints.front().sample_count;
  all.quantisation = joints.front().quantisation;
  const std::size_t coarse = joints.front().coarse_symbols.size() / 3;
  all.coarse_symbols.resize(coarse * 3 * G);
  for (std::size_t g = 0; g < G; ++g) {
    for (std::size_t m = 0; m < coarse; ++m) {
      std::copy_n(joints[g].coarse_symbols.begin() + 3 * m, 3,
                  all.coarse_symbols.begin() + (m * G + g) * 3);
    }
  }
  all.detail_symbols.resize(joints.front().detail_symbols.size());
  for (std::size_t level = 0; level < all.detail_symbols.size(); ++level) {
    const std::size_t samples = joints.front().detail_symbols[level].size() / 3;
    std::vector<std::int32_t>& out = all.detail_symbols[level];
    out.resize(samples * 3 * G);
    for (std::size_t g = 0; g < G; ++g) {
      for (std::size_t m = 0; m < samples; ++m) {
        std::copy_n(joints[g].detail_symbols[level].begin() + 3 * m, 3,
                    out.begin() + (m * G + g) * 3);
      }
    }
  }
  return all;
}

}  // namespace

Eigen::Vector3d Encoder::compensated_residual(int joint, std::size_t f,
                                              const Eigen::Quaterniond& base,
                                              const Eigen::Quaterniond& parent_global) const {
  const std::size_t J = source_.skeleton.joint_count();
  const Eigen::Quaterniond wanted =
      (parent_global.conjugate() * source_.global_rotations[f * J + joint]).normalized();
  return math::so3_log_at(base, wanted);
}

Eigen::Quaterniond Encoder::with_residual(int joint, const Eigen::Quaterniond& base,
                                          const Eigen::Vector3d& residual) const {
  return without_residual(joint, base * math::so3_exp(residual));
}

Eigen::Quaterniond Encoder::without_residual(int joint, const Eigen::Quaterniond& base) const {
  const motion::RotationOrder& order = source_.rotation_orders[joint];
  return is_subset(order) ? Assembler::expressible(order, base) : base;
}

bool Encoder::code_under_parent(int joint, std::size_t first, std::size_t n,
                                const Eigen::Quaterniond* base,
                                const Eigen::Quaterniond* parent_global, std::size_t stride,
                                const std::vector<double>& steps, int dropped_levels,
                                Eigen::MatrixXd& wanted, math::QuantisedPyramid& pyramid,
                                Eigen::MatrixXd& recon) const {
  wanted.resize(3, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    wanted.col(static_cast<Eigen::Index>(i)) =
        compensated_residual(joint, first + i, base[i * stride], parent_global[i * stride]);
  }
  if (!math::encode_closed_loop(normalised(wanted, steps),
                                unit_quantisation(n, 1.0, dropped_levels), &pyramid, &recon)) {
    return false;
  }
  denormalise(recon, steps);
  return true;
}

void Encoder::global_rotations(const Eigen::Quaterniond* local, std::size_t frames,
                               Eigen::Quaterniond* global) const {
  const motion::Skeleton& skeleton = source_.skeleton;
  const std::size_t J = skeleton.joint_count();
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t j = 0; j < J; ++j) {
      const int parent = skeleton.joints[j].parent;
      global[f * J + j] = parent < 0 ? local[f * J + j] : global[f * J + parent] * local[f * J + j];
    }
  }
}

bool Encoder::code_compensated_residuals(const Params& p, std::size_t first, std::size_t n,
                                         const motion::Clip& decoded, Eigen::MatrixXd& wanted,
                                         Eigen::MatrixXd& residuals,
                                         math::QuantisedPyramid& pyramid) const {
  const motion::Skeleton& skeleton = source_.skeleton;
  const std::size_t J = skeleton.joint_count();
  const std::size_t G = source_.layout.governed.size();
  // The block's decoded global rotations (sample-major), built parents first.
  std::vector<Eigen::Quaterniond> global(n * J);
  std::vector<math::QuantisedPyramid> pyramids(G);
  wanted.resize(3 * G, n);
  residuals.resize(3 * G, n);
  Eigen::MatrixXd joint_wanted;
  Eigen::MatrixXd recon;
  std::vector<double> steps(3);
  for (std::size_t j = 0; j < J; ++j) {
    const int joint = static_cast<int>(j);
    const int parent = skeleton.joints[j].parent;
    const int g = source_.governed_index[j];
    if (g >= 0) {
      std::copy_n(p.residual_steps.begin() + 3 * g, 3, steps.begin());
      if (!code_under_parent(joint, first, n, decoded.frame_rotations(first) + j,
                             global.data() + parent, J, steps, p.dropped_levels, joint_wanted,
                             pyramids[g], recon)) {
        return false;
      }
      wanted.middleRows(3 * g, 3) = joint_wanted;
      residuals.middleRows(3 * g, 3) = recon;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Quaterniond& base = decoded.frame_rotations(first + i)[j];
      const Eigen::Quaterniond local =
          g >= 0 ? with_residual(joint, base, recon.col(i)) : without_residual(joint, base);
      global[i * J + j] = parent < 0 ? local : global[i * J + parent] * local;
    }
  }
  pyramid = joined(pyramids);
  return true;
}

}  // namespace mocarc::codec::pga
