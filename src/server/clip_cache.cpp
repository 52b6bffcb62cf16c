#include "server/clip_cache.h"

#include <map>

#include "core/hash.h"

namespace mocarc::server {

namespace {

std::size_t estimate_bytes(const CachedClip& clip) {
  const store::ClipPayload& head = clip.head;
  const store::ClipRecord& r = head.record;
  std::size_t bytes = sizeof(CachedClip) + head.header.capacity() + r.name.size() +
                      r.collection.size() + r.source_path.size() + r.source_hash.size() +
                      r.codec.size() + r.codec_variant.size() + r.ingested_at.size() +
                      clip.tiles.capacity() * sizeof(Tile);
  for (const motion::Joint& j : head.skeleton.joints) {
    bytes += sizeof(motion::Joint) + j.name.capacity() +
             j.channels.capacity() * sizeof(motion::ChannelType);
  }
  for (const store::StoredModel& m : head.models) {
    bytes += sizeof(store::StoredModel) + m.payload.capacity() + m.content_hash.capacity() +
             m.topology_hash.capacity();
  }
  return bytes;
}

// The blocks of the stream with the most of them, if they cover the clip's frames end to end
// (every codec here blocks all its streams alike; a layout that does not tile is decoded per
// range instead).
std::vector<Tile> tiles_of(const std::vector<store::BlockSpan>& spans, std::int64_t frames) {
  std::map<std::string, std::vector<Tile>> by_stream;
  for (const store::BlockSpan& s : spans) {
    by_stream[s.stream].push_back(Tile{s.first_frame, s.frame_count});
  }
  const std::vector<Tile>* finest = nullptr;
  for (const auto& [stream, tiles] : by_stream) {
    if (!finest || tiles.size() > finest->size()) finest = &tiles;
  }
  if (!finest) return {};
  std::int64_t next = 0;
  for (const Tile& t : *finest) {
    if (t.first_frame != next || t.frame_count <= 0) return {};
    next += t.frame_count;
  }
  if (next != frames) return {};
  return *finest;
}

}  // namespace

std::shared_ptr<const CachedClip> make_cached_clip(store::ClipPayload head,
                                                   const std::vector<store::BlockSpan>& spans) {
  auto clip = std::make_shared<CachedClip>();
  clip->header_checksum = checksum64(head.header);
  clip->tiles = tiles_of(spans, head.record.frames);
  clip->head = std::move(head);
  clip->head.blocks.clear();
  clip->head.blocks.shrink_to_fit();
  clip->bytes = estimate_bytes(*clip);
  return clip;
}

std::size_t decoded_bytes(const service::DecodedFrames& tile) {
  const motion::Clip& clip = tile.clip;
  return sizeof(service::DecodedFrames) + clip.rotations.capacity() * sizeof(Eigen::Quaterniond) +
         clip.translations.capacity() * sizeof(Eigen::Vector3d) +
         clip.translated_joints.capacity() * sizeof(int) +
         clip.euler_anchors.capacity() * sizeof(motion::EulerAnchor) +
         tile.rows.capacity() * sizeof(double);
}

}  // namespace mocarc::server
