#include "io/file_text.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>

#include "io/motion_file.h"

namespace mocarc::io {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

Error too_big(const std::string& path, std::size_t bytes) {
  return make_error(ErrorCode::kInvalidInput, path + ": file is " + std::to_string(bytes) +
                                                  " bytes or more, over the limit of " +
                                                  std::to_string(ReadLimits::kMaxFileBytes) +
                                                  " bytes");
}

}  // namespace

Result<std::string> read_file_text(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) {
    return make_error(ErrorCode::kNotFound, path + ": no such file");
  }
  if (ec) return make_error(ErrorCode::kIo, path + ": cannot read: " + ec.message());
  if (status.type() == fs::file_type::directory) {
    return make_error(ErrorCode::kInvalidInput, path + ": is a directory, not a file");
  }

  // The size is only a hint (pipes have none, files may grow): the read loop enforces the cap.
  std::size_t expected = 0;
  if (status.type() == fs::file_type::regular) {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec) {
      if (size > ReadLimits::kMaxFileBytes) return too_big(path, static_cast<std::size_t>(size));
      expected = static_cast<std::size_t>(size);
    }
  }

  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) {
    const int err = errno;
    return make_error(err == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo,
                      path + ": cannot open: " + std::strerror(err));
  }

  // One byte more than expected, so that a file that grew is noticed without a second pass.
  std::string text(expected + 1, '\0');
  std::size_t used = 0;
  for (;;) {
    if (used == text.size()) {
      text.resize(std::min<std::size_t>(ReadLimits::kMaxFileBytes + 1,
                                        std::max<std::size_t>(text.size() * 2, 1 << 16)));
    }
    const std::size_t got = std::fread(text.data() + used, 1, text.size() - used, file.get());
    used += got;
    if (used > ReadLimits::kMaxFileBytes) return too_big(path, used);
    if (got == 0) {
      if (std::ferror(file.get())) {
        return make_error(ErrorCode::kIo, path + ": read failed: " + std::strerror(errno));
      }
      break;
    }
  }
  text.resize(used);
  return text;
}

}  // namespace mocarc::io
