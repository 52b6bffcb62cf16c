// What the server keeps decoded between requests, each bounded in bytes (server/lru_cache.h):
// - clip heads (record, skeleton, header, the pose models its segments use, where its blocks
//   lie), so that a hot clip is served without reading and parsing them again;
// - decoded tiles: the frames of one block of a clip, so that a range whose tiles are cached is
//   served without reading or decoding a block. A range's frames are the same whether decoded
//   alone or cut from its tiles (the codec decodes blocks independently).
// A clip id's stored bytes never change (a replaced clip gets a new id), so entries cannot go
// stale; those of a removed clip only age out.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "motion/clip.h"
#include "server/lru_cache.h"
#include "service/decoded_frames.h"
#include "store/archive.h"

namespace mocarc::server {

// The frames one decode covers: a block of the clip's most finely blocked stream.
struct Tile {
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
};

struct CachedClip {
  store::ClipPayload head;  // as load_clip returns it for an empty range: no blocks
  std::uint64_t header_checksum = 0;
  std::vector<Tile> tiles;  // ascending; empty when the blocks do not tile the clip
  std::size_t bytes = 0;    // what the entry holds, estimated
};

// A head as the cache keeps it, with its checksum, tiles and size worked out from the spans of
// the clip's blocks.
std::shared_ptr<const CachedClip> make_cached_clip(store::ClipPayload head,
                                                   const std::vector<store::BlockSpan>& spans);

class ClipCache : public LruCache<std::int64_t, CachedClip> {
 public:
  using LruCache::insert;
  using LruCache::LruCache;
  void insert(std::shared_ptr<const CachedClip> clip) {
    if (clip) insert(clip->head.record.id, clip, clip->bytes);
  }
};

struct TileKey {
  std::int64_t clip_id = 0;
  std::int64_t first_frame = 0;
  bool operator==(const TileKey&) const = default;
};
struct TileKeyHash {
  std::size_t operator()(const TileKey& k) const {
    return std::hash<std::int64_t>()(k.clip_id * 1000003 + k.first_frame);
  }
};

// A decoded tile keeps its channel rows (service/decoded_frames.h): they are worked out once per
// tile, not per request.
using TileCache = LruCache<TileKey, service::DecodedFrames, TileKeyHash>;

// The bytes a decoded tile holds.
std::size_t decoded_bytes(const service::DecodedFrames& tile);

}  // namespace mocarc::server
