#include "codec/entropy.h"

#include <zstd.h>

#include <algorithm>
#include <cassert>
#include <memory>
#include <string>

namespace mocarc::codec {

namespace {

struct CctxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DctxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

// One context per thread, reused: creating one per call costs more than decoding a small block.
// A context is scratch memory; every call resets it (the one-shot ZSTD_compressCCtx and
// ZSTD_decompressDCtx), so no call's result depends on the calls before it.
ZSTD_CCtx* thread_cctx() {
  thread_local std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx(ZSTD_createCCtx());
  return cctx.get();
}
ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, DctxDeleter> dctx(ZSTD_createDCtx());
  return dctx.get();
}

}  // namespace

Bytes zstd_compress(ByteView data, int level) {
  level = std::clamp(level, 1, ZSTD_maxCLevel());
  Bytes out(ZSTD_compressBound(data.size()));
  // ZSTD_compressCCtx writes the content size into the frame header, which decompression needs.
  const std::size_t n =
      ZSTD_compressCCtx(thread_cctx(), out.data(), out.size(), data.data(), data.size(), level);
  // Into a buffer of ZSTD_compressBound bytes, compression cannot fail.
  assert(!ZSTD_isError(n));
  out.resize(ZSTD_isError(n) ? 0 : n);
  return out;
}

Result<Bytes> zstd_decompress(ByteView data, std::size_t max_bytes, std::string_view what) {
  const std::string name(what);
  auto corrupt = [&](const std::string& message) {
    return make_error(ErrorCode::kCorrupt, name + ": " + message);
  };
  const unsigned long long declared = ZSTD_getFrameContentSize(data.data(), data.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) {
    return corrupt("not a zstd frame (" + std::to_string(data.size()) + " bytes)");
  }
  if (declared == ZSTD_CONTENTSIZE_UNKNOWN) {
    return corrupt("zstd frame does not declare its decompressed size");
  }
  if (declared > max_bytes) {
    return corrupt("zstd frame declares " + std::to_string(declared) + " bytes, over the cap of " +
                   std::to_string(max_bytes));
  }
  const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(data.data(), data.size());
  if (ZSTD_isError(frame_bytes)) {
    return corrupt(std::string("zstd frame is malformed: ") + ZSTD_getErrorName(frame_bytes));
  }
  if (frame_bytes != data.size()) {
    return corrupt(std::to_string(data.size() - frame_bytes) + " bytes follow the zstd frame");
  }
  Bytes out(static_cast<std::size_t>(declared));
  const std::size_t n =
      ZSTD_decompressDCtx(thread_dctx(), out.data(), out.size(), data.data(), data.size());
  if (ZSTD_isError(n)) {
    return corrupt(std::string("zstd decompression failed: ") + ZSTD_getErrorName(n));
  }
  if (n != out.size()) {
    return corrupt("zstd frame decoded to " + std::to_string(n) + " bytes, declared " +
                   std::to_string(out.size()));
  }
  return out;
}

}  // namespace mocarc::codec
