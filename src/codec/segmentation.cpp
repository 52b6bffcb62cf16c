#include "codec/segmentation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "math/so3.h"

namespace mocarc::codec {

namespace {

// The governed joints' rotation vectors of one frame.
Eigen::VectorXd pose_features(const motion::Clip& clip, std::size_t f,
                              const std::vector<int>& joints) {
  Eigen::VectorXd x(3 * joints.size());
  const Eigen::Quaterniond* q = clip.frame_rotations(f);
  for (std::size_t i = 0; i < joints.size(); ++i) x.segment<3>(3 * i) = math::so3_log(q[joints[i]]);
  return x;
}

// The subspace of a window of samples: mean and the leading r directions.
struct Subspace {
  Eigen::VectorXd mean;
  Eigen::MatrixXd basis;  // d x r

  double error(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd c = x - mean;
    return (c - basis * (basis.transpose() * c)).squaredNorm();
  }
};

// Fits samples [a, b); r < 0 chooses the smallest r that keeps `explained` of the variance.
Subspace fit(const std::vector<Eigen::VectorXd>& x, std::size_t a, std::size_t b, int& r,
             double explained) {
  const Eigen::Index d = x[a].size();
  Subspace s;
  s.mean = Eigen::VectorXd::Zero(d);
  for (std::size_t i = a; i < b; ++i) s.mean += x[i];
  s.mean /= static_cast<double>(b - a);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
  for (std::size_t i = a; i < b; ++i) {
    const Eigen::VectorXd c = x[i] - s.mean;
    cov.selfadjointView<Eigen::Lower>().rankUpdate(c);
  }
  cov = cov.selfadjointView<Eigen::Lower>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::VectorXd values = eig.eigenvalues().reverse();  // descending
  if (r < 0) {
    const double total = std::max(values.sum(), 1e-300);
    double kept = 0.0;
    r = 0;
    while (r < d && kept < explained * total) kept += values[r++];
    r = std::max(r, 1);
  }
  s.basis = eig.eigenvectors().rowwise().reverse().leftCols(std::min<Eigen::Index>(r, d));
  return s;
}

}  // namespace

std::vector<FrameSpan> segment_motion(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                      const SegmentationOptions& options) {
  const std::size_t F = clip.frame_count;
  if (F == 0) return {};
  const std::vector<FrameSpan> whole = {{0, F}};
  std::vector<int> joints;
  for (int j = 1; j < skeleton.joint_count(); ++j) {
    if (skeleton.rotation_order(j).count > 0) joints.push_back(j);
  }
  const double dt = clip.frame_time_s;
  if (joints.empty() || !(dt > 0.0)) return whole;
  const std::size_t step = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::lround(1.0 / (options.sample_hz * dt))));
  const auto samples_for = [&](double seconds) {
    return std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil(seconds / (step * dt))));
  };
  const std::size_t min_n = samples_for(options.min_seconds);
  const std::size_t max_n = samples_for(options.max_seconds);
  const std::size_t persist = samples_for(options.persist_seconds);
  const std::size_t refit = samples_for(1.0);
  std::vector<Eigen::VectorXd> x;
  for (std::size_t f = 0; f < F; f += step) x.push_back(pose_features(clip, f, joints));
  const std::size_t M = x.size();
  if (M < 2 * min_n) return whole;

  // Per frame, how fast the pose moves (sum of joint angular speeds): boundaries go to slow
  // frames, where a jump between two segments' decodings shows least.
  auto speed = [&](std::size_t f) {
    double s = 0.0;
    const Eigen::Quaterniond* a = clip.frame_rotations(f);
    const Eigen::Quaterniond* b = clip.frame_rotations(std::min(f + 1, F - 1));
    for (int j : joints) s += math::so3_log_at(a[j], b[j]).norm();
    return s;
  };
  const auto snap = static_cast<std::size_t>(std::lround(options.snap_seconds / dt));
  const std::size_t min_frames = min_n * step;

  std::vector<std::size_t> cuts;  // frames
  std::size_t start = 0;          // sample
  while (M - start >= 2 * min_n) {
    int r = -1;
    Subspace sub = fit(x, start, start + min_n, r, options.explained);
    double mean = 0.0, sd = 0.0;
    auto window_stats = [&](std::size_t end) {
      double s1 = 0.0, s2 = 0.0;
      for (std::size_t i = start; i < end; ++i) {
        const double e = sub.error(x[i]);
        s1 += e;
        s2 += e * e;
      }
      const double n = static_cast<double>(end - start);
      mean = s1 / n;
      sd = std::sqrt(std::max(0.0, s2 / n - mean * mean));
    };
    window_stats(start + min_n);
    std::size_t cut = 0, run = 0;
    for (std::size_t i = start + min_n; i < M; ++i) {
      if (i - start >= max_n) {
        cut = i;
        break;
      }
      const bool outside = sub.error(x[i]) > mean + options.sigmas * sd + 1e-12;
      run = outside ? run + 1 : 0;
      if (run >= persist) {
        cut = i + 1 - run;
        break;
      }
      if (!outside && (i + 1 - start) % refit == 0) {
        sub = fit(x, start, i + 1, r, options.explained);
        window_stats(i + 1);
      }
    }
    if (cut == 0 || M - cut < min_n) break;
    // Snap to the slowest frame nearby, keeping both sides at least min_seconds long.
    const std::size_t frame = cut * step;
    const std::size_t previous = cuts.empty() ? 0 : cuts.back();
    const std::size_t lo = std::max(previous + min_frames, frame > snap ? frame - snap : 0);
    const std::size_t hi = std::min(F - std::min(F, min_frames), frame + snap);
    std::size_t best = frame;
    if (lo <= hi) {
      best = std::clamp(frame, lo, hi);
      double slowest = speed(best);
      for (std::size_t f = lo; f <= hi; ++f) {
        const double s = speed(f);
        if (s < slowest) {
          slowest = s;
          best = f;
        }
      }
    }
    if (best <= previous || best >= F) break;
    cuts.push_back(best);
    start = (best + step - 1) / step;
  }
  std::vector<FrameSpan> spans;
  std::size_t first = 0;
  for (std::size_t c : cuts) {
    spans.push_back({first, c - first});
    first = c;
  }
  spans.push_back({first, F - first});
  return spans;
}

}  // namespace mocarc::codec
