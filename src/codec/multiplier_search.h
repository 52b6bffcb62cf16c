// The rate search both codecs run (docs/codec.md, the reference codec's and the PGA codec's rate
// control): the largest common multiplier of the bound's steps whose trial meets the target.
// Doublings from 1 until a trial misses (halvings when 1 misses), then bisections in log scale
// between the last pass and the first miss.
#pragma once

#include <functional>
#include <optional>

namespace mocarc::codec {

struct MultiplierSchedule {
  int max_doublings = 0;  // multipliers 2, 4, .., 2^max_doublings at most
  int max_halvings = 0;   // when 1 misses: 1/2, 1/4, .., 2^-max_halvings at most
  int bisections = 0;     // between the last pass and the first miss
  // Whether a multiplier found by halving is bisected too (or kept as found).
  bool bisect_after_halving = false;
};

// `passes(m)` runs the trial at multiplier m and says whether it meets the target. Returns the
// multiplier of the last trial that passed (the largest one found), or nothing when 1 and every
// halving miss.
std::optional<double> search_multiplier(const MultiplierSchedule& schedule,
                                        const std::function<bool(double)>& passes);

}  // namespace mocarc::codec
