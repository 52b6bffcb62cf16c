// The storage report as JSON: what `mocarc report --json` prints and the server's /report
// serves. Totals, ratio, bytes per second of motion, and the breakdown by stream kind, by
// collection and by codec variant; by skeleton, top and worst clips, model sharing, the error
// distribution, SQLite pages, and (when asked for) one clip's detail.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "store/archive.h"

namespace mocarc::service {

nlohmann::json storage_report_json(const store::StorageReport& report);

}  // namespace mocarc::service
