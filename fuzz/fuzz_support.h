// What the fuzz targets share: the repository's test data (clips and goldens, loaded once),
// and re-framing a fuzzed payload so that it passes the blob checksum and reaches the decoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "codec/codec.h"
#include "core/blob.h"
#include "core/bytes.h"
#include "io/motion_file.h"

namespace mocarc::fuzz {

// Aborts (a finding) with a message when `condition` is false: an invariant the target checks.
void require(bool condition, const char* what);

// tests/data/NAME, read whole; aborts when missing (the targets cannot run without their data).
std::string data_text(const std::string& name);

// A BVH clip of tests/data, parsed once.
const io::MotionFile& data_clip(const std::string& name);

// A golden of tests/data/golden: the clip's encoded parts and the source they decode against.
struct Golden {
  std::string name;  // "pga_v8_modelled"
  const io::MotionFile* source = nullptr;
  Bytes header;
  std::vector<codec::EncodedBlock> blocks;
  std::vector<codec::EncodedModel> models;
};

// Every golden of one codec, in a fixed order (a target's input picks one by index).
const std::vector<Golden>& goldens(std::string_view codec_name);

// The payload of a framed blob (the bytes after the header); empty when it is too short.
ByteView payload_of(ByteView blob);
// `payload` framed as `kind` with the format version of `like` (a blob of the same kind).
Bytes reframe_like(ByteView like, BlobKind kind, ByteView payload);

// Decodes the whole clip of `golden` from the given parts; the result (often an error) is
// returned for targets that check more.
Result<motion::Clip> decode_parts(const codec::Codec& codec, const Golden& golden, ByteView header,
                                  std::span<const codec::BlockRef> blocks,
                                  std::span<const codec::ModelRef> models, std::size_t first,
                                  std::size_t count);

std::vector<codec::BlockRef> block_refs_of(const Golden& golden);
std::vector<codec::ModelRef> model_refs_of(const Golden& golden);

}  // namespace mocarc::fuzz
