#include "server/archive_pool.h"

namespace mocarc::server {

Result<std::unique_ptr<ArchivePool>> ArchivePool::open(const std::string& path) {
  std::unique_ptr<ArchivePool> pool(new ArchivePool(path));
  auto first = store::Archive::open(path, store::Archive::OpenMode::kMustExist);
  if (!first) return first.error();
  pool->idle_.push_back(std::move(*first));
  pool->opened_ = 1;
  return pool;
}

ArchivePool::Lease::~Lease() {
  if (archive_) pool_->give_back(std::move(archive_));
}

Result<ArchivePool::Lease> ArchivePool::acquire() {
  {
    const std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      std::unique_ptr<store::Archive> archive = std::move(idle_.back());
      idle_.pop_back();
      return Lease(*this, std::move(archive));
    }
  }
  // Opened outside the lock: opening reads the schema, which may wait on a writer.
  auto archive = store::Archive::open(path_, store::Archive::OpenMode::kMustExist);
  if (!archive) return archive.error();
  const std::lock_guard lock(mutex_);
  ++opened_;
  return Lease(*this, std::move(*archive));
}

std::size_t ArchivePool::connections() const {
  const std::lock_guard lock(mutex_);
  return opened_;
}

void ArchivePool::give_back(std::unique_ptr<store::Archive> archive) {
  const std::lock_guard lock(mutex_);
  idle_.push_back(std::move(archive));
}

}  // namespace mocarc::server
