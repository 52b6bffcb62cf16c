#include "fuzz_support.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "io/bvh_reader.h"

namespace mocarc::fuzz {

namespace {

// Which clip each golden was written from (tests/codec/golden_test.cpp).
struct GoldenFile {
  const char* codec;
  const char* name;
  const char* clip;
};
constexpr GoldenFile kGoldenFiles[] = {
    {"reference", "reference_v2", "dataset-1_dash_normal_001.bvh"},
    {"pga", "pga_v8", "dataset-1_dash_normal_001.bvh"},
    {"pga", "pga_v8_modelled", "02_01.bvh"},
    {"pga", "pga_v8_raw_sections", "dataset-1_dash_normal_001.bvh"},
    {"pga", "pga_v8_zstd_sections", "fixtures/alternating.bvh"},
};

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "fuzz support: %s\n", what.c_str());
  std::abort();
}

ByteView view_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// The golden file layout of tests/codec/golden_test.cpp (pack): header, blocks, then models.
Golden unpack(const std::string& name, const std::string& text, const io::MotionFile* source) {
  Golden g;
  g.name = name;
  g.source = source;
  ByteReader r(view_of(text), name);
  std::uint64_t n = 0, count = 0;
  ByteView view;
  if (!(r.varint(n) && r.bytes(n, view))) die(name + ": bad header");
  g.header.assign(view.begin(), view.end());
  if (!r.varint(count)) die(name + ": bad block count");
  for (std::uint64_t i = 0; i < count; ++i) {
    codec::EncodedBlock b;
    std::uint64_t first = 0, frames = 0;
    if (!(r.string(b.stream, 64) && r.varint(first) && r.varint(frames) && r.varint(n) &&
          r.bytes(n, view)))
      die(name + ": bad block");
    b.first_frame = static_cast<std::uint32_t>(first);
    b.frame_count = static_cast<std::uint32_t>(frames);
    b.payload.assign(view.begin(), view.end());
    g.blocks.push_back(std::move(b));
  }
  if (!r.at_end()) {
    if (!r.varint(count)) die(name + ": bad model count");
    for (std::uint64_t i = 0; i < count; ++i) {
      codec::EncodedModel m;
      if (!(r.string(m.content_hash, 64) && r.varint(n) && r.bytes(n, view)))
        die(name + ": bad model");
      m.payload.assign(view.begin(), view.end());
      g.models.push_back(std::move(m));
    }
  }
  return g;
}

}  // namespace

void require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "invariant broken: %s\n", what);
  std::abort();
}

std::string data_text(const std::string& name) {
  const std::string path = std::string(MOCARC_FUZZ_DATA_DIR) + "/" + name;
  std::ifstream in(path, std::ios::binary);
  if (!in) die("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const io::MotionFile& data_clip(const std::string& name) {
  static std::map<std::string, std::unique_ptr<io::MotionFile>> clips;
  auto& slot = clips[name];
  if (!slot) {
    auto file = io::read_bvh(data_text(name), name);
    if (!file) die(file.error().message);
    slot = std::make_unique<io::MotionFile>(std::move(*file));
  }
  return *slot;
}

const std::vector<Golden>& goldens(std::string_view codec_name) {
  static std::map<std::string, std::vector<Golden>, std::less<>> loaded;
  auto it = loaded.find(codec_name);
  if (it != loaded.end()) return it->second;
  std::vector<Golden> list;
  for (const GoldenFile& f : kGoldenFiles) {
    if (codec_name != f.codec) continue;
    list.push_back(
        unpack(f.name, data_text(std::string("golden/") + f.name + ".bin"), &data_clip(f.clip)));
  }
  return loaded.emplace(std::string(codec_name), std::move(list)).first->second;
}

ByteView payload_of(ByteView blob) {
  return blob.size() < kBlobHeaderBytes ? ByteView{} : blob.subspan(kBlobHeaderBytes);
}

Bytes reframe_like(ByteView like, BlobKind kind, ByteView payload) {
  const std::uint16_t version =
      like.size() >= 6 ? static_cast<std::uint16_t>(like[4] | (like[5] << 8)) : 1;
  return frame_blob(kind, version, payload);
}

std::vector<codec::BlockRef> block_refs_of(const Golden& golden) {
  std::vector<codec::BlockRef> refs;
  for (const auto& b : golden.blocks)
    refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  return refs;
}

std::vector<codec::ModelRef> model_refs_of(const Golden& golden) {
  std::vector<codec::ModelRef> refs;
  for (const auto& m : golden.models) refs.push_back({m.content_hash, m.payload});
  return refs;
}

Result<motion::Clip> decode_parts(const codec::Codec& codec, const Golden& golden, ByteView header,
                                  std::span<const codec::BlockRef> blocks,
                                  std::span<const codec::ModelRef> models, std::size_t first,
                                  std::size_t count) {
  const io::MotionFile& source = *golden.source;
  auto decoded =
      codec.decode(source.skeleton, header, models, blocks, source.clip.frame_count, first, count);
  if (decoded) {
    require(decoded->frame_count == count, "a decode returns the frames asked for");
    require(decoded->rotations.size() == count * static_cast<std::size_t>(decoded->joint_count),
            "a decoded clip holds one rotation per joint and frame");
  }
  return decoded;
}

}  // namespace mocarc::fuzz
