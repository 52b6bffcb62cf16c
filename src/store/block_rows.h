// Block rows as the archive reads them, for loading a whole clip (archive.cpp) and a frame range
// (archive_query.cpp) alike.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "core/error.h"
#include "store/archive.h"
#include "store/statement.h"

namespace mocarc::store {

// The end of [first, first + count), saturated, so that "to the end" may be a huge count.
inline std::int64_t saturated_end(std::int64_t first, std::int64_t count) {
  return count > std::numeric_limits<std::int64_t>::max() - first
             ? std::numeric_limits<std::int64_t>::max()
             : first + count;
}

// The block of a row selected as (id, stream, first_frame, frame_count, checksum, payload); a
// corrupt error naming `where` and the block when its payload does not match its checksum.
Result<StoredBlock> read_block_row(const Statement& q, const std::string& where);

}  // namespace mocarc::store
