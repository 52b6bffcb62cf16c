// The storage report with what only the codecs know: the PGA codec's blocks (one blob holding
// every stream of a block) are split into their streams (root, coefficients, end_joints,
// translations, residuals and the block's framing), so that the report's breakdown by stream
// kind says where the motion's bytes go. `mocarc report` and the server's /report use it.
#pragma once

#include "store/archive.h"

namespace mocarc::service {

// Archive::report with the codecs' block splitters added to `options`.
Result<store::StorageReport> storage_report(store::Archive& archive,
                                            store::ReportOptions options = {});

}  // namespace mocarc::service
