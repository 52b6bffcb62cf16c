// Ingest: sources in, clips archived. Workers read, parse and encode in parallel; the calling
// thread is the one writer and commits each clip in its own transaction, after checking the
// decoded clip against the source. A failing file is reported and the rest go on.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "service/units.h"
#include "store/archive.h"

namespace mocarc::service {

struct IngestOptions {
  std::string collection = "default";
  std::string units;  // "" when not declared: then each file's are detected
  TargetSpec target = default_target();
  std::string codec = "pga";
  bool replace = false;
  int jobs = 0;  // 0: the machine's cores
  // Offer the archive's pose models (and this ingest's) to every clip; off: each clip's own.
  bool shared_models = true;
  // Workers that share an archive (several ingest processes, on one machine or several) claim
  // each new clip before encoding it, for this many seconds; a worker killed mid-clip leaves a
  // claim that expires, and another worker takes the file then (store::Archive::claim_source).
  std::int64_t claim_lease_s = 600;
  std::optional<std::string> asf;

  Status validate() const;
};

// kClaimedElsewhere: another ingest worker holds the clip's claim and encodes it.
enum class IngestOutcome { kArchived, kReplaced, kUnchanged, kClaimedElsewhere, kFailed };

struct IngestFileResult {
  std::string name;
  std::string path;
  IngestOutcome outcome = IngestOutcome::kFailed;
  std::string reason;     // for kFailed: the error message
  bool conflict = false;  // for kFailed: other content is archived under the name
  std::int64_t frames = 0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
  double max_err = 0.0;
  double distortion = 0.0;
  double shell_distance = 0.0;  // the tolerance's metric (0: joint positions)
  double metric_max_err = 0.0;  // the error reached on it
  std::string units;            // the clip's units: declared, detected, or "" (source units)
  bool units_detected = false;  // found from the skeleton's size (service/unit_detection.h)
  std::string warning;          // e.g. a skeleton of no human size when units were detected
  // Each connection to the database server lost on the way (a restart) and the retry after it,
  // as "PATH: what failed; reconnected, retrying (attempt 2 of 3)".
  std::vector<std::string> notes;
};

struct IngestSummary {
  std::vector<IngestFileResult> files;
  int archived = 0, unchanged = 0, claimed_elsewhere = 0, failed = 0;
  std::int64_t frames = 0;  // frames encoded in this run
  std::int64_t raw_f32_bytes = 0, stored_bytes = 0;
  double seconds = 0.0;
  std::string error;  // set when the ingest could not start (nothing was archived)
};

struct IngestProgress {
  std::size_t done = 0, total = 0;
  std::int64_t frames = 0;
  double seconds = 0.0;
  // Source files' sizes, done and in all (for an ETA: clips vary in length, bytes less so).
  std::int64_t source_bytes_done = 0, source_bytes_total = 0;
  int failed = 0;
};

using ProgressCallback = std::function<void(const IngestProgress&)>;

IngestSummary ingest(store::Archive& archive, const std::vector<std::string>& paths,
                     const IngestOptions& options, const ProgressCallback& progress = {});

// One source already in memory (an upload to the server): `path` names it in messages
// ("walk.bvh:12:3: ...") and as the clip's source path.
struct SourceText {
  std::string name;
  std::string path;
  std::string text;      // the .bvh or .amc
  std::string asf_path;  // for an .amc: its skeleton's name and text
  std::string asf_text;
};

// The same checks, encoding, verification and one transaction as ingest() for that one source,
// on the calling thread; options.jobs is not used.
IngestFileResult ingest_text(store::Archive& archive, const SourceText& source,
                             const IngestOptions& options);

}  // namespace mocarc::service
