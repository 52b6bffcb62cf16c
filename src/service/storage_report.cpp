#include "service/storage_report.h"

#include <string>

#include "codec/pga_codec.h"

namespace mocarc::service {

Result<store::StorageReport> storage_report(store::Archive& archive, store::ReportOptions options) {
  options.split_streams[std::string(codec::kPgaBlockStream)] =
      [](ByteView payload) -> Result<std::vector<store::StreamSection>> {
    auto parts = codec::PgaCodec::block_stream_bytes(payload);
    if (!parts) return parts.error();
    std::vector<store::StreamSection> sections;
    for (const codec::StreamBytes& part : *parts) {
      sections.push_back({part.stream, static_cast<std::int64_t>(part.bytes)});
    }
    return sections;
  };
  return archive.report(options);
}

}  // namespace mocarc::service
