// A clip's metadata as JSON: the object `mocarc ls --json` prints for each clip and the server's
// /clips lists, and the fuller one /clips/{clip} serves.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "store/archive.h"

namespace mocarc::service {

// id, name, collection, frames, fps, frame_time_s, joints, channels, raw_f32_bytes,
// stored_bytes, codec, codec_variant, units, the error target and the achieved max_err,
// mean_err and d, source_path.
nlohmann::json clip_json(const store::ClipRecord& clip);

// clip_json and everything else the archive records of the clip: its skeleton id, source
// format, hash and size, duration, ratio, bytes_per_second, ingest time, and its segments with
// their models. The one place where what a clip's detail holds is decided.
nlohmann::json clip_detail_json(const store::ClipRecord& clip,
                                const std::vector<store::SegmentRecord>& segments);

}  // namespace mocarc::service
