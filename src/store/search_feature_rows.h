// The search_features rows as insert_clip writes them and verify_storage checks them
// (search_features.cpp), inside the caller's transaction or read.
#pragma once

#include <string>
#include <vector>

#include "store/records.h"
#include "store/sql.h"

namespace mocarc::store {

Status insert_search_features(Connection& c, std::int64_t clip_id,
                              const NewSearchFeatures& features, const std::string& where);
// Each row's blob has a sound framing.
Status verify_search_features(Connection& c, std::vector<VerifyProblem>& problems);

}  // namespace mocarc::store
