// One segment's parameters as the header stores them, and their step grids.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "codec/pga_codec.h"
#include "codec/pose_model.h"
#include "math/pga.h"

namespace mocarc::codec::pga {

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
inline double stored(double v) { return static_cast<double>(static_cast<float>(v)); }

// 2^(e/8), the same on every machine: a table of eighth octaves and an exact power of two.
double eighth_octaves(int e);

double residual_step(double base, int exponent);

// Residual steps from their stored form: a base step and eighth-octave exponents.
void set_residual_grid(Params& p, double base, std::vector<int> exponents);

// Per joint steps rounded down onto the grid of the smallest, for all three axes of each.
void snap_residual_steps(Params& p, const std::vector<double>& joint_steps);

void set_model(Params& p, QuantisedPoseModel q, const std::vector<int>& governed);

// How many non-root translation slots move (are streamed).
std::size_t moving_count(const Params& p);

}  // namespace mocarc::codec::pga
