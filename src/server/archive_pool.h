// Connections to one archive for the server's worker threads. A connection serves one request
// at a time: a worker leases one for a request and gives it back, so there are as many
// connections as requests ever ran at once (at most the worker count). In WAL mode they all
// read while an ingest writes, each from its own snapshot.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/error.h"
#include "store/archive.h"

namespace mocarc::server {

class ArchivePool {
 public:
  // Opens the first connection now, so that a missing or foreign file fails here, not on the
  // first request.
  static Result<std::unique_ptr<ArchivePool>> open(const std::string& path);

  class Lease {
   public:
    Lease(ArchivePool& pool, std::unique_ptr<store::Archive> archive)
        : pool_(&pool), archive_(std::move(archive)) {}
    Lease(Lease&&) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    ~Lease();
    store::Archive& operator*() const { return *archive_; }
    store::Archive* operator->() const { return archive_.get(); }

   private:
    ArchivePool* pool_;
    std::unique_ptr<store::Archive> archive_;
  };

  // An idle connection, or a new one.
  Result<Lease> acquire();
  std::size_t connections() const;

 private:
  explicit ArchivePool(std::string path) : path_(std::move(path)) {}
  void give_back(std::unique_ptr<store::Archive> archive);

  const std::string path_;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<store::Archive>> idle_;
  std::size_t opened_ = 0;
};

}  // namespace mocarc::server
