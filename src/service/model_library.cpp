#include "service/model_library.h"

namespace mocarc::service {

Status ModelLibrary::load(store::Archive& archive) {
  auto stored = archive.list_models(static_cast<std::int64_t>(capacity_));
  if (!stored) return stored.error();
  std::lock_guard lock(mutex_);
  for (store::StoredModel& m : *stored) {
    auto model = codec::make_shared_pose_model(std::move(m.payload), m.topology_hash);
    if (!model) return model.error();
    add_locked(std::move(*model));
  }
  return Status::success();
}

codec::EncodeContext ModelLibrary::context() const {
  std::lock_guard lock(mutex_);
  return codec::EncodeContext{models_};
}

void ModelLibrary::add(const std::vector<codec::EncodedModel>& models) {
  for (const codec::EncodedModel& m : models) {
    if (m.reused) continue;
    {
      std::lock_guard lock(mutex_);
      if (hashes_.count(m.content_hash) > 0 || models_.size() >= capacity_) continue;
    }
    auto model = codec::make_shared_pose_model(m.payload, m.topology_hash);
    if (!model) continue;  // the encoder just wrote it: cannot fail
    std::lock_guard lock(mutex_);
    add_locked(std::move(*model));
  }
}

std::size_t ModelLibrary::size() const {
  std::lock_guard lock(mutex_);
  return models_.size();
}

void ModelLibrary::add_locked(std::shared_ptr<const codec::SharedPoseModel> model) {
  if (models_.size() >= capacity_ || !hashes_.insert(model->content_hash).second) return;
  models_.push_back(std::move(model));
}

}  // namespace mocarc::service
