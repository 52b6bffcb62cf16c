// A clip's metadata as JSON: the object `mocarc ls --json` prints for each clip and the server's
// /clips lists, and the fuller one /clips/{clip} serves.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "store/archive.h"

namespace mocarc::service {

// The metric a clip's tolerance held: "joints", or "shell 3cm" ("shell 0.53" in source units
// where the units are not known); "" for a clip without a tolerance.
std::string metric_label(const store::ClipRecord& clip);

// id, name, collection, frames, fps, frame_time_s, joints, channels, raw_f32_bytes,
// stored_bytes, codec, codec_variant, units, the error target (and a tolerance beside a target
// distortion), the metric and the error reached on it, the achieved max_err, mean_err and d,
// source_path.
nlohmann::json clip_json(const store::ClipRecord& clip);

// clip_json and everything else the archive records of the clip: its skeleton id, source
// format, hash and size, duration, ratio, bytes_per_second, ingest time, and its segments with
// their models. The one place where what a clip's detail holds is decided.
nlohmann::json clip_detail_json(const store::ClipRecord& clip,
                                const std::vector<store::SegmentRecord>& segments);

}  // namespace mocarc::service
