// The pose model decoder (codec/pose_model.h). Input: one byte choosing a golden with models
// (tests/data/golden/pga_*), one byte choosing its model, then a model payload framed with
// that model's format version. The model is read and offered for reuse, and the golden decoded
// with it: the golden header's hash of the model is rewritten to the new model's, so that the
// decoder gets past the hash check to the model's contents.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "codec/pga_codec.h"
#include "codec/pose_model.h"
#include "core/hash.h"
#include "fuzz_support.h"

using namespace mocarc;

namespace {

// The raw bytes of a hash written as hex digits, as the header stores them.
Bytes hash_bytes(const std::string& hex) {
  Bytes out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  return out;
}

// The header payload with every copy of the hash `from` made `to`.
Bytes with_hash_replaced(ByteView payload, const std::string& from_hex, const std::string& to_hex) {
  Bytes out(payload.begin(), payload.end());
  const Bytes from = hash_bytes(from_hex), to = hash_bytes(to_hex);
  if (from.size() != to.size() || from.empty()) return out;
  auto at = out.begin();
  while ((at = std::search(at, out.end(), from.begin(), from.end())) != out.end()) {
    std::copy(to.begin(), to.end(), at);
    at += static_cast<std::ptrdiff_t>(to.size());
  }
  return out;
}

// Goldens whose header names a model; the header holds each model's hash where the target
// rewrites it.
std::vector<const fuzz::Golden*> with_models() {
  std::vector<const fuzz::Golden*> out;
  for (const fuzz::Golden& g : fuzz::goldens("pga")) {
    if (g.models.empty()) continue;
    const ByteView header = fuzz::payload_of(g.header);
    for (const codec::EncodedModel& m : g.models) {
      const Bytes hash = hash_bytes(m.content_hash);
      fuzz::require(
          std::search(header.begin(), header.end(), hash.begin(), hash.end()) != header.end(),
          "a golden header holds its models' hashes");
    }
    out.push_back(&g);
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  static const std::vector<const fuzz::Golden*> goldens = with_models();
  const fuzz::Golden& golden = *goldens[data[0] % goldens.size()];
  const std::size_t index = data[1] % golden.models.size();
  const codec::EncodedModel& original = golden.models[index];
  Bytes model = fuzz::reframe_like(original.payload, BlobKind::kPoseModel, {data + 2, size - 2});

  auto parsed = codec::read_pose_model(model, "fuzz model");
  if (parsed) {
    fuzz::require(
        parsed->direction_symbols.size() ==
            parsed->mean_rotvec.size() * static_cast<std::size_t>(parsed->component_count()),
        "a model holds 3n x K directions");
    (void)codec::make_shared_pose_model(model, "0123456789abcdef0123456789abcdef");
  } else {
    fuzz::require(parsed.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
  }

  const std::string hash = content_hash_hex(model);
  const Bytes header = fuzz::reframe_like(
      golden.header, BlobKind::kPgaHeader,
      with_hash_replaced(fuzz::payload_of(golden.header), original.content_hash, hash));
  auto models = fuzz::model_refs_of(golden);
  models[index] = {hash, model};
  const auto blocks = fuzz::block_refs_of(golden);
  const codec::PgaCodec codec;
  auto decoded =
      fuzz::decode_parts(codec, golden, header, blocks, models, 0, golden.source->clip.frame_count);
  if (!decoded) fuzz::require(decoded.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
  return 0;
}
