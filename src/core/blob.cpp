#include "core/blob.h"

#include <string>

#include "core/hash.h"

namespace mocarc {

namespace {
constexpr std::uint8_t kMagic[4] = {'M', 'C', 'A', 'B'};
}

Bytes frame_blob(BlobKind kind, std::uint16_t format_version, ByteView payload) {
  ByteWriter w;
  w.buffer().reserve(kBlobHeaderBytes + payload.size());
  for (std::uint8_t b : kMagic) w.u8(b);
  w.u16(format_version);
  w.u16(static_cast<std::uint16_t>(kind));
  w.u32(static_cast<std::uint32_t>(payload.size()));
  w.u64(checksum64(payload));
  w.bytes(payload);
  return w.take();
}

Result<OpenedBlob> open_blob(ByteView blob, BlobKind kind, std::uint16_t max_version,
                             std::string_view what) {
  const std::string name(what);
  auto corrupt = [&](const std::string& message) {
    return make_error(ErrorCode::kCorrupt, name + ": " + message);
  };
  if (blob.size() < kBlobHeaderBytes) {
    return corrupt("blob of " + std::to_string(blob.size()) + " bytes is shorter than its " +
                   std::to_string(kBlobHeaderBytes) + "-byte header");
  }
  for (int i = 0; i < 4; ++i) {
    if (blob[i] != kMagic[i]) return corrupt("bad magic (not a mocarc blob)");
  }
  ByteReader r(blob.subspan(4), name);
  std::uint16_t version = 0, stored_kind = 0;
  std::uint32_t size = 0;
  std::uint64_t checksum = 0;
  (void)(r.u16(version) && r.u16(stored_kind) && r.u32(size) && r.u64(checksum));
  if (stored_kind != static_cast<std::uint16_t>(kind)) {
    return corrupt("blob kind " + std::to_string(stored_kind) + ", expected " +
                   std::to_string(static_cast<int>(kind)));
  }
  if (version == 0 || version > max_version) {
    return corrupt("format version " + std::to_string(version) +
                   " is not supported (this build reads up to " + std::to_string(max_version) +
                   ")");
  }
  if (size != blob.size() - kBlobHeaderBytes) {
    return corrupt("payload size " + std::to_string(size) + " does not match the blob's " +
                   std::to_string(blob.size() - kBlobHeaderBytes) + " bytes");
  }
  const ByteView payload = blob.subspan(kBlobHeaderBytes);
  if (checksum64(payload) != checksum) return corrupt("checksum mismatch");
  return OpenedBlob{version, payload};
}

}  // namespace mocarc
