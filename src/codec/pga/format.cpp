#include "codec/pga/format.h"

#include "codec/pga_codec.h"

namespace mocarc::codec::pga {

Error corrupt(const std::string& message) {
  return make_error(ErrorCode::kCorrupt, "pga: " + message);
}

// Opens a header or block blob, which must be of kPgaFormatVersion (open_blob takes any version
// up to it).
Result<OpenedBlob> open_current(ByteView blob, BlobKind kind, const std::string& what) {
  auto opened = open_blob(blob, kind, kPgaFormatVersion, what);
  if (!opened) return opened.error();
  if (opened->format_version != kPgaFormatVersion) {
    return make_error(ErrorCode::kCorrupt, what + ": written by an unreleased mocarc format " +
                                               std::to_string(opened->format_version) +
                                               "; re-ingest");
  }
  return opened;
}

}  // namespace mocarc::codec::pga
