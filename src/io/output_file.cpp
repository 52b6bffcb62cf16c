#include "io/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <system_error>
#include <utility>

namespace mocarc::io {

namespace fs = std::filesystem;

namespace {

// Linux's own limit on the symlinks one path may go through (MAXSYMLINKS).
constexpr int kMaxSymlinks = 40;

Error io_error(const std::string& named, const std::string& what) {
  return make_error(ErrorCode::kIo, named + ": " + what);
}

// `path` with every symlink on the final name followed: the file the link chain ends at, which
// need not exist yet (a dangling link names the file to create).
Result<fs::path> follow_symlinks(const std::string& named) {
  fs::path path = named;
  for (int hops = 0; hops <= kMaxSymlinks; ++hops) {
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(path, ec);
    if (status.type() != fs::file_type::symlink) return path;
    const fs::path link = fs::read_symlink(path, ec);
    if (ec)
      return io_error(named, "cannot read the symlink " + path.string() + ": " + ec.message());
    path = link.is_absolute() ? link : path.parent_path() / link;
  }
  return io_error(named, "too many levels of symbolic links");
}

// Creates a new, empty file beside `target` that nothing else uses. Mode 0666 as the umask
// allows, as for any new file; a file it replaces lends it its permissions instead.
Result<std::string> create_partial(const std::string& named, const fs::path& target,
                                   std::optional<fs::perms> replaced_perms) {
  const auto seed =
      static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count());
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = target.string() + ".partial." + std::to_string(::getpid()) + "." +
                             std::to_string((seed + attempt) % 1000000);
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      if (errno == EEXIST) continue;
      return io_error(
          named, "cannot create a file in " +
                     (target.has_parent_path() ? target.parent_path().string() : std::string(".")) +
                     ": " + std::strerror(errno));
    }
    if (replaced_perms) ::fchmod(fd, static_cast<mode_t>(*replaced_perms));
    ::close(fd);
    return name;
  }
  return io_error(named, "cannot find a free name beside it for the partial file");
}

}  // namespace

Result<OutputFile> OutputFile::open(const std::string& path) {
  if (path.empty()) return make_error(ErrorCode::kUsage, "output file name is empty");
  auto target = follow_symlinks(path);
  if (!target) return target.error();
  const std::string shown =
      target->string() == path ? path : path + " (a symlink to " + target->string() + ")";

  std::error_code ec;
  const fs::file_status status = fs::symlink_status(*target, ec);
  OutputFile out;
  out.named_ = path;
  out.target_ = target->string();
  std::optional<fs::perms> replaced_perms;
  switch (status.type()) {
    case fs::file_type::not_found: {
      const fs::path folder = target->has_parent_path() ? target->parent_path() : fs::path(".");
      const fs::file_status folder_status = fs::status(folder, ec);
      if (folder_status.type() == fs::file_type::not_found) {
        return make_error(ErrorCode::kNotFound,
                          shown + ": folder " + folder.string() + " does not exist");
      }
      if (folder_status.type() != fs::file_type::directory) {
        return make_error(ErrorCode::kUsage, shown + ": " + folder.string() + " is not a folder");
      }
      out.mode_ = Mode::kReplace;
      break;
    }
    case fs::file_type::regular:
      out.mode_ = Mode::kReplace;
      replaced_perms = status.permissions() & fs::perms::mask;
      break;
    case fs::file_type::directory:
      return make_error(
          ErrorCode::kUsage,
          shown + ": is a directory; name a file to write (or - for standard output)");
    case fs::file_type::character:
    case fs::file_type::block:
    case fs::file_type::fifo:
    case fs::file_type::socket:
      out.mode_ = Mode::kInPlace;
      break;
    default:
      if (ec) return io_error(shown, "cannot inspect: " + ec.message());
      return io_error(shown, "cannot write to this kind of file");
  }

  std::string open_name = out.target_;
  if (out.mode_ == Mode::kReplace) {
    auto partial = create_partial(shown, *target, replaced_perms);
    if (!partial) return partial.error();
    out.partial_ = *partial;
    open_name = out.partial_;
  }
  // Devices and FIFOs ignore truncation; a FIFO's open waits for its reader.
  out.stream_ = std::make_unique<std::ofstream>(open_name, std::ios::binary | std::ios::trunc);
  if (!*out.stream_) {
    const int err = errno;
    out.discard();
    return io_error(shown, std::string("cannot open for writing: ") + std::strerror(err));
  }
  return out;
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : named_(std::move(other.named_)),
      target_(std::move(other.target_)),
      partial_(std::exchange(other.partial_, std::string())),
      mode_(other.mode_),
      stream_(std::move(other.stream_)) {}

OutputFile& OutputFile::operator=(OutputFile&& other) noexcept {
  if (this != &other) {
    discard();
    named_ = std::move(other.named_);
    target_ = std::move(other.target_);
    partial_ = std::exchange(other.partial_, std::string());
    mode_ = other.mode_;
    stream_ = std::move(other.stream_);
  }
  return *this;
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() {
  stream_.reset();
  if (!partial_.empty()) {
    std::error_code ec;
    fs::remove(partial_, ec);
    partial_.clear();
  }
}

Status OutputFile::commit() {
  if (!stream_) return io_error(named_, "already closed");
  stream_->flush();
  stream_->close();
  if (stream_->fail()) {
    const int err = errno;
    discard();
    return io_error(named_, std::string("write failed") +
                                (err != 0 ? std::string(": ") + std::strerror(err) : ""));
  }
  stream_.reset();
  if (mode_ == Mode::kReplace) {
    std::error_code ec;
    fs::rename(partial_, target_, ec);
    if (ec) {
      discard();
      return io_error(named_, "cannot rename into place: " + ec.message());
    }
    partial_.clear();
  }
  return Status::success();
}

}  // namespace mocarc::io
