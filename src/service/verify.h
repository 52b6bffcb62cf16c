// `mocarc verify`: the store's integrity checks, then a decode of every clip's every block.
#pragma once

#include <vector>

#include "store/archive.h"

namespace mocarc::service {

struct VerifySummary {
  std::int64_t clips = 0;
  std::int64_t frames_decoded = 0;
  std::vector<store::VerifyProblem> problems;
};

Result<VerifySummary> verify_archive(store::Archive& archive);

}  // namespace mocarc::service
