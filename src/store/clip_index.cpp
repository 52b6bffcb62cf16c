#include "store/clip_index.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "core/hash.h"

namespace mocarc::store {

namespace {

void put_varint(Bytes& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

void put_text(Bytes& out, std::string_view text) {
  put_varint(out, text.size());
  out.insert(out.end(), text.begin(), text.end());
}

class Reader {
 public:
  Reader(ByteView bytes, std::string_view where) : bytes_(bytes), where_(where) {}

  Result<std::uint64_t> varint(const char* what) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (at_ >= bytes_.size()) return fail(std::string(what) + " runs past the end");
      const std::uint8_t b = bytes_[at_++];
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if ((b & 0x80) == 0) return v;
    }
    return fail(std::string(what) + " is a varint longer than 64 bits");
  }
  // A count or size that must fit in what is left (each element takes a byte at least).
  Result<std::int64_t> bounded(const char* what, std::uint64_t per_element = 1) {
    auto v = varint(what);
    if (!v) return v.error();
    if (*v > (bytes_.size() - at_) / per_element + 1) {
      return fail(std::string(what) + " " + std::to_string(*v) + " is more than the index holds");
    }
    return static_cast<std::int64_t>(*v);
  }
  Result<std::int64_t> number(const char* what) {
    auto v = varint(what);
    if (!v) return v.error();
    if (*v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 4)) {
      return fail(std::string(what) + " " + std::to_string(*v) + " is out of range");
    }
    return static_cast<std::int64_t>(*v);
  }
  Result<std::string> text(const char* what) {
    auto size = bounded(what);
    if (!size) return size.error();
    if (static_cast<std::size_t>(*size) > bytes_.size() - at_) {
      return fail(std::string(what) + " runs past the end");
    }
    std::string out(reinterpret_cast<const char*>(bytes_.data() + at_),
                    static_cast<std::size_t>(*size));
    at_ += static_cast<std::size_t>(*size);
    return out;
  }
  std::size_t at() const { return at_; }
  Error fail(const std::string& what) const {
    return make_error(ErrorCode::kCorrupt, std::string(where_) + ": block index: " + what +
                                               " (at byte " + std::to_string(at_) + ")");
  }

 private:
  ByteView bytes_;
  std::string_view where_;
  std::size_t at_ = 0;
};

}  // namespace

std::int64_t ClipIndex::body_size() const {
  std::int64_t size = header_size;
  for (const IndexedBlock& b : blocks) size += b.size;
  return size;
}

Bytes encode_clip_index(ClipIndex& index) {
  std::vector<std::string> streams;
  for (const IndexedBlock& b : index.blocks) {
    if (streams.empty() || streams.back() != b.stream) streams.push_back(b.stream);
  }
  std::vector<std::int64_t> models;
  for (const IndexedSegment& g : index.segments) {
    if (g.model_id && std::find(models.begin(), models.end(), *g.model_id) == models.end())
      models.push_back(*g.model_id);
  }
  Bytes out;
  out.push_back(kClipIndexVersion);
  put_varint(out, static_cast<std::uint64_t>(index.header_size));
  put_varint(out, static_cast<std::uint64_t>(index.euler_anchor_bytes));
  put_varint(out, streams.size());
  for (const std::string& s : streams) put_text(out, s);
  put_varint(out, index.segments.size());
  std::int64_t next_frame = 0;
  for (IndexedSegment& g : index.segments) {
    g.first_frame = next_frame;
    next_frame += g.frame_count;
    put_varint(out, static_cast<std::uint64_t>(g.frame_count));
    const auto model =
        g.model_id ? std::find(models.begin(), models.end(), *g.model_id) - models.begin() + 1 : 0;
    put_varint(out, static_cast<std::uint64_t>(model));
    put_text(out, g.variant);
  }
  put_varint(out, models.size());
  for (std::int64_t id : models) put_varint(out, static_cast<std::uint64_t>(id));
  put_varint(out, index.blocks.size());
  std::int64_t offset = index.header_size;
  std::size_t stream = 0;
  std::int64_t stream_end = 0;
  for (std::size_t i = 0; i < index.blocks.size(); ++i) {
    IndexedBlock& b = index.blocks[i];
    if (i > 0 && b.stream != index.blocks[i - 1].stream) {
      ++stream;
      stream_end = 0;
    }
    b.offset = offset;
    offset += b.size;
    put_varint(out, stream);
    // Blocks of a stream usually follow each other: the gap is 0 and takes one byte. A block
    // that starts before the previous one ends (overlapping streams) stores the gap as 0 and
    // the overlap in its sign bit.
    const std::int64_t gap = b.first_frame - stream_end;
    put_varint(out, gap >= 0 ? static_cast<std::uint64_t>(gap) << 1
                             : (static_cast<std::uint64_t>(-gap) << 1) | 1);
    put_varint(out, static_cast<std::uint64_t>(b.frame_count));
    put_varint(out, static_cast<std::uint64_t>(b.size));
    stream_end = b.first_frame + b.frame_count;
  }
  const std::uint64_t sum = checksum64(out);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(sum >> (8 * i)));
  return out;
}

Result<ClipIndex> decode_clip_index(ByteView bytes, std::int64_t body_size,
                                    std::string_view where) {
  Reader r(bytes, where);
  if (bytes.size() < 9) return r.fail("it is " + std::to_string(bytes.size()) + " bytes long");
  const ByteView covered = bytes.first(bytes.size() - 8);
  std::uint64_t stored = 0;
  for (int i = 0; i < 8; ++i)
    stored |= static_cast<std::uint64_t>(bytes[covered.size() + i]) << (8 * i);
  if (checksum64(covered) != stored) return r.fail("checksum mismatch");
  if (bytes[0] != kClipIndexVersion) {
    return r.fail("version " + std::to_string(bytes[0]) + " is not one this build reads (" +
                  std::to_string(kClipIndexVersion) + ")");
  }
  Reader in(covered.subspan(1), where);
  ClipIndex index;
  auto header = in.number("header size");
  if (!header) return header.error();
  index.header_size = *header;
  auto anchor_bytes = in.number("Euler anchor bytes");
  if (!anchor_bytes) return anchor_bytes.error();
  if (*anchor_bytes > index.header_size)
    return r.fail(std::to_string(*anchor_bytes) + " bytes of Euler anchors in a header of " +
                  std::to_string(index.header_size));
  index.euler_anchor_bytes = *anchor_bytes;
  auto stream_count = in.bounded("stream count");
  if (!stream_count) return stream_count.error();
  std::vector<std::string> streams;
  for (std::int64_t i = 0; i < *stream_count; ++i) {
    auto s = in.text("stream name");
    if (!s) return s.error();
    streams.push_back(std::move(*s));
  }
  auto segment_count = in.bounded("segment count", 3);
  if (!segment_count) return segment_count.error();
  std::vector<std::uint64_t> model_refs;
  std::int64_t next_frame = 0;
  for (std::int64_t i = 0; i < *segment_count; ++i) {
    IndexedSegment g;
    auto frames = in.number("segment frame count");
    if (!frames) return frames.error();
    auto model = in.varint("segment model");
    if (!model) return model.error();
    auto variant = in.text("segment variant");
    if (!variant) return variant.error();
    g.first_frame = next_frame;
    g.frame_count = *frames;
    g.variant = std::move(*variant);
    next_frame += *frames;
    model_refs.push_back(*model);
    index.segments.push_back(std::move(g));
  }
  auto model_count = in.bounded("model count");
  if (!model_count) return model_count.error();
  std::vector<std::int64_t> models;
  for (std::int64_t i = 0; i < *model_count; ++i) {
    auto id = in.number("model id");
    if (!id) return id.error();
    models.push_back(*id);
  }
  for (std::size_t i = 0; i < model_refs.size(); ++i) {
    if (model_refs[i] > models.size()) {
      return in.fail("segment " + std::to_string(i) + " names model " +
                     std::to_string(model_refs[i]) + " of " + std::to_string(models.size()));
    }
    if (model_refs[i] > 0) index.segments[i].model_id = models[model_refs[i] - 1];
  }
  auto block_count = in.bounded("block count", 4);
  if (!block_count) return block_count.error();
  std::int64_t offset = index.header_size;
  std::uint64_t last_stream = 0;
  std::int64_t stream_end = 0;
  for (std::int64_t i = 0; i < *block_count; ++i) {
    IndexedBlock b;
    auto stream = in.varint("block stream");
    if (!stream) return stream.error();
    if (*stream >= streams.size() || (i > 0 && *stream < last_stream)) {
      return in.fail("block " + std::to_string(i) + " names stream " + std::to_string(*stream) +
                     " out of order or of " + std::to_string(streams.size()));
    }
    if (i == 0 || *stream != last_stream) stream_end = 0;
    last_stream = *stream;
    auto gap = in.number("block first frame");
    if (!gap) return gap.error();
    auto frames = in.number("block frame count");
    if (!frames) return frames.error();
    auto size = in.number("block size");
    if (!size) return size.error();
    const std::int64_t magnitude = *gap >> 1;
    b.stream = streams[*stream];
    b.first_frame = (*gap & 1) ? stream_end - magnitude : stream_end + magnitude;
    if (b.first_frame < 0) return in.fail("block " + std::to_string(i) + " starts before frame 0");
    b.frame_count = *frames;
    b.offset = offset;
    b.size = *size;
    // Sizes are each below a quarter of the range; their sum must not wrap either.
    if (*size > std::numeric_limits<std::int64_t>::max() / 4 - offset)
      return in.fail("block " + std::to_string(i) + " ends past any body's size");
    offset += *size;
    stream_end = b.first_frame + b.frame_count;
    // The next block's gap from this end is stored doubled (its sign bit) and must read back as
    // a number: an end the encoder could not write again is refused here.
    if (stream_end > std::numeric_limits<std::int64_t>::max() / 8)
      return in.fail("block " + std::to_string(i) + " ends past frame " +
                     std::to_string(std::numeric_limits<std::int64_t>::max() / 8));
    index.blocks.push_back(std::move(b));
  }
  if (in.at() != covered.size() - 1) {
    return in.fail(std::to_string(covered.size() - 1 - in.at()) + " bytes after the last block");
  }
  if (body_size >= 0 && offset != body_size) {
    return r.fail("the header and blocks take " + std::to_string(offset) + " bytes, the body has " +
                  std::to_string(body_size));
  }
  return index;
}

std::vector<std::size_t> blocks_overlapping(const ClipIndex& index, std::int64_t first,
                                            std::int64_t end) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < index.blocks.size(); ++i) {
    const IndexedBlock& b = index.blocks[i];
    if (b.first_frame < end && b.first_frame + b.frame_count > first) out.push_back(i);
  }
  return out;
}

int segment_of(const ClipIndex& index, std::int64_t frame) {
  for (std::size_t i = index.segments.size(); i-- > 0;) {
    if (index.segments[i].first_frame <= frame) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace mocarc::store
