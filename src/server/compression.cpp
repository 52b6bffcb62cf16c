#include "server/compression.h"

#include <brotli/encode.h>
#include <zlib.h>

#include <stdexcept>

namespace mocarc::server {

namespace {

// Brotli's middle quality: most of its gain over gzip on number text, at gzip's speed (the
// default, 11, is a hundred times slower).
constexpr int kBrotliQuality = 5;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool compressible(std::string_view content_type) {
  const std::string_view type = trim(content_type.substr(0, content_type.find(';')));
  return type.substr(0, 5) == "text/" || type == "application/json";
}

// Whether the coding is in the list with a q-value above 0 ("gzip", "gzip;q=0.5", "*").
bool accepts(std::string_view header, std::string_view coding) {
  bool star = false, named = false, named_refused = false;
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    header = comma == std::string_view::npos ? std::string_view() : header.substr(comma + 1);
    const std::size_t semi = item.find(';');
    const std::string_view name = trim(item.substr(0, semi));
    bool refused = false;
    if (semi != std::string_view::npos) {
      std::string_view param = trim(item.substr(semi + 1));
      if (param.substr(0, 2) == "q=" || param.substr(0, 2) == "Q=") {
        const std::string_view q = trim(param.substr(2));
        refused = !q.empty() && q.find_first_not_of("0.") == std::string_view::npos;
      }
    }
    if (name == coding) {
      named = true;
      named_refused = refused;
    } else if (name == "*") {
      star = !refused;
    }
  }
  return named ? !named_refused : star;
}

class GzipCompressor : public Compressor {
 public:
  GzipCompressor() {
    // 15 + 16: a gzip wrapper rather than zlib's.
    if (deflateInit2(&z_, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) !=
        Z_OK) {
      throw std::runtime_error("gzip: deflateInit2 failed");
    }
  }
  ~GzipCompressor() override { deflateEnd(&z_); }
  void append(std::string_view in, std::string& out) override { run(in, Z_NO_FLUSH, out); }
  void finish(std::string& out) override { run({}, Z_FINISH, out); }

 private:
  void run(std::string_view in, int flush, std::string& out) {
    z_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
    z_.avail_in = static_cast<uInt>(in.size());
    char buffer[16384];
    int rc = Z_OK;
    do {
      z_.next_out = reinterpret_cast<Bytef*>(buffer);
      z_.avail_out = sizeof buffer;
      rc = deflate(&z_, flush);
      out.append(buffer, sizeof buffer - z_.avail_out);
    } while (z_.avail_out == 0 || (flush == Z_FINISH && rc == Z_OK));
  }
  z_stream z_{};
};

class BrotliCompressor : public Compressor {
 public:
  BrotliCompressor() : state_(BrotliEncoderCreateInstance(nullptr, nullptr, nullptr)) {
    if (!state_) throw std::runtime_error("br: BrotliEncoderCreateInstance failed");
    BrotliEncoderSetParameter(state_, BROTLI_PARAM_QUALITY, kBrotliQuality);
  }
  ~BrotliCompressor() override { BrotliEncoderDestroyInstance(state_); }
  void append(std::string_view in, std::string& out) override {
    run(in, BROTLI_OPERATION_PROCESS, out);
  }
  void finish(std::string& out) override { run({}, BROTLI_OPERATION_FINISH, out); }

 private:
  void run(std::string_view in, BrotliEncoderOperation op, std::string& out) {
    std::size_t available_in = in.size();
    const auto* next_in = reinterpret_cast<const std::uint8_t*>(in.data());
    for (;;) {
      std::size_t available_out = 0;
      if (!BrotliEncoderCompressStream(state_, op, &available_in, &next_in, &available_out, nullptr,
                                       nullptr)) {
        throw std::runtime_error("br: compression failed");
      }
      std::size_t size = 0;
      const std::uint8_t* produced = BrotliEncoderTakeOutput(state_, &size);
      out.append(reinterpret_cast<const char*>(produced), size);
      const bool done =
          op == BROTLI_OPERATION_FINISH ? BrotliEncoderIsFinished(state_) != 0 : available_in == 0;
      if (done && !BrotliEncoderHasMoreOutput(state_)) return;
    }
  }
  BrotliEncoderState* state_;
};

}  // namespace

ContentCoding choose_coding(std::string_view accept_encoding, std::string_view content_type) {
  if (accept_encoding.empty() || !compressible(content_type)) return ContentCoding::kIdentity;
  if (accepts(accept_encoding, "br")) return ContentCoding::kBrotli;
  if (accepts(accept_encoding, "gzip")) return ContentCoding::kGzip;
  return ContentCoding::kIdentity;
}

std::string_view coding_name(ContentCoding coding) {
  switch (coding) {
    case ContentCoding::kGzip:
      return "gzip";
    case ContentCoding::kBrotli:
      return "br";
    case ContentCoding::kIdentity:
      break;
  }
  return "";
}

std::unique_ptr<Compressor> Compressor::make(ContentCoding coding) {
  switch (coding) {
    case ContentCoding::kGzip:
      return std::make_unique<GzipCompressor>();
    case ContentCoding::kBrotli:
      return std::make_unique<BrotliCompressor>();
    case ContentCoding::kIdentity:
      break;
  }
  return nullptr;
}

std::string compress(std::string_view body, ContentCoding coding) {
  auto coder = Compressor::make(coding);
  if (!coder) return std::string(body);
  std::string out;
  out.reserve(body.size() / 4 + 64);
  coder->append(body, out);
  coder->finish(out);
  return out;
}

}  // namespace mocarc::server
