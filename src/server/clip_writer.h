// Changes to the archive through the API: uploads (PUT /collections/{collection}/clips/{name})
// and removals (DELETE /clips/{clip}). They go through one connection of their own, one at a
// time (the server runs them on its single writer thread; SQLite has one writer anyway), while
// readers go on from their own snapshots. An upload is ingested as `mocarc ingest` ingests a
// file (service::ingest_text): the same validation, messages and one transaction.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "server/api.h"
#include "store/archive.h"

namespace mocarc::server {

class ClipWriter {
 public:
  static Result<std::unique_ptr<ClipWriter>> open(const std::string& db_path);

  // 201 and the clip's record when archived (or replaced, with replace=1), 200 when the same
  // bytes are there already, 409 when other bytes are (without replace=1), 400 for a bad file
  // or parameter ("NAME.bvh:LINE:COL: ..."). The body is a BVH file, or a multipart form with an
  // .amc and its .asf.
  ApiResponse put(const std::string& collection, const std::string& name,
                  const ApiRequest& request);
  // As `mocarc rm`: the clip, and what only it used. 200 with what was removed.
  ApiResponse remove(const std::string& id_or_name, const QueryParams& params);

 private:
  explicit ClipWriter(std::unique_ptr<store::Archive> archive) : archive_(std::move(archive)) {}
  std::mutex mutex_;
  std::unique_ptr<store::Archive> archive_;
};

}  // namespace mocarc::server
