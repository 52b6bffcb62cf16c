// The ingest progress line drawn on a terminal: a bar, clips done of all, failures, frames, rate
// and the time left. Only drawn when stderr is a terminal (cli/ingest_command.cpp).
#pragma once

#include <string>

#include "service/ingest.h"

namespace mocarc::cli {

// The time left, from the share of the sources' bytes done (clips vary in length, their files'
// sizes follow it), or of the clips when sizes are unknown. Negative when nothing is done yet.
double ingest_eta_seconds(const service::IngestProgress& p);

// "[#######.........]  42/174 clips  1 failed  12345 frames  3456 frames/s  ETA 0:12", without
// a line break; the last call (done == total) gives the elapsed time instead of the ETA.
std::string ingest_progress_line(const service::IngestProgress& p);

// "0:07", "12:34", "1:02:03".
std::string clock_text(double seconds);

}  // namespace mocarc::cli
