// Writing a file the user named (`extract -o OUT`) without harming what the name points at.
// A regular file, or a name nothing has yet, is written beside its target and renamed into place,
// so a failure leaves the old file whole and no half-written one. Devices, FIFOs and sockets are
// written straight (renaming onto /dev/null would replace the device node). A symlink is
// followed to its target, which is then treated as above; the link stays. A directory, or a
// target whose folder does not exist, is refused before anything is written.
#pragma once

#include <fstream>
#include <memory>
#include <string>

#include "core/error.h"

namespace mocarc::io {

class OutputFile {
 public:
  // How `path` will be written, after following its symlinks.
  enum class Mode { kReplace, kInPlace };

  static Result<OutputFile> open(const std::string& path);

  OutputFile(OutputFile&&) noexcept;
  OutputFile& operator=(OutputFile&&) noexcept;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  // Without a successful commit() the partial file beside the target is removed.
  ~OutputFile();

  std::ostream& stream() { return *stream_; }
  Mode mode() const { return mode_; }
  // The file that is written: `path` with its symlinks followed.
  const std::string& target() const { return target_; }

  // Flushes and closes; in kReplace mode, renames the partial file onto the target.
  Status commit();

 private:
  OutputFile() = default;
  void discard();

  std::string named_;    // as the user gave it, for messages
  std::string target_;   // symlinks followed
  std::string partial_;  // kReplace: the file beside the target that is renamed onto it
  Mode mode_ = Mode::kReplace;
  std::unique_ptr<std::ofstream> stream_;
};

}  // namespace mocarc::io
