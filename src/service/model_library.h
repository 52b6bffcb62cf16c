// The pose models an ingest offers its encoders for reuse: the archive's most used models, and
// every model the clips of this ingest add, shared by the worker threads. Bounded in number, so
// that the time an encoder spends choosing among them stays bounded too.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <unordered_set>
#include <vector>

#include "codec/codec.h"
#include "codec/pose_model.h"
#include "store/archive.h"

namespace mocarc::service {

class ModelLibrary {
 public:
  explicit ModelLibrary(std::size_t capacity = 256) : capacity_(capacity) {}

  // Adds the archive's most used models (up to the capacity).
  Status load(store::Archive& archive);
  // What an encoder may reuse now.
  codec::EncodeContext context() const;
  // Adds the models a clip made (models already present or over the capacity are skipped).
  void add(const std::vector<codec::EncodedModel>& models);
  std::size_t size() const;

 private:
  void add_locked(std::shared_ptr<const codec::SharedPoseModel> model);

  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const codec::SharedPoseModel>> models_;
  std::unordered_set<std::string> hashes_;
};

}  // namespace mocarc::service
