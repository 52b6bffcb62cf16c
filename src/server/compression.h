// Content codings for text answers (JSON, CSV, BVH, metrics): gzip through zlib and br through
// brotli, chosen from the client's Accept-Encoding. Binary answers (npy) are left alone: float
// bits compress poorly and cost the CPU the server is short of.
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace mocarc::server {

enum class ContentCoding { kIdentity, kGzip, kBrotli };

// The coding for an answer of `content_type` to a client that sent `accept_encoding`: br when
// it is accepted, else gzip, else identity; a coding with q=0 is refused.
ContentCoding choose_coding(std::string_view accept_encoding, std::string_view content_type);
// "gzip", "br", or "" for identity.
std::string_view coding_name(ContentCoding coding);

// A coder fed piece by piece (a streamed answer), whose output is taken as it grows.
class Compressor {
 public:
  static std::unique_ptr<Compressor> make(ContentCoding coding);
  virtual ~Compressor() = default;
  // Appends the coded form of `in` (some of it may be held back) to `out`; `finish` flushes
  // the end of the stream.
  virtual void append(std::string_view in, std::string& out) = 0;
  virtual void finish(std::string& out) = 0;
};

// A whole body at once.
std::string compress(std::string_view body, ContentCoding coding);

}  // namespace mocarc::server
