// Archive::verify_storage: the database's own checks, then every stored blob's framing and
// checksum, every clip's block index against its body, and the rows that say which clips use
// which models against the indexes, and the clips' ranks on shared rows. Decoding is the
// service's part (service/verify.h).
#include <functional>
#include <map>

#include "core/hash.h"
#include "motion/skeleton.h"
#include "store/archive.h"
#include "store/archive_rows.h"
#include "store/search_feature_rows.h"

namespace mocarc::store {

namespace {

void check_blob(ByteView blob, const std::string& where, std::vector<VerifyProblem>& problems) {
  auto framing = check_framing(blob, "framing");
  if (!framing) problems.push_back({where, framing.error().message});
}

void check_clip(Statement& q, std::vector<VerifyProblem>& problems,
                std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t>& uses) {
  const std::int64_t clip_id = q.column_int64(0);
  const std::string where = "clip " + std::to_string(clip_id) + " (" +
                            clip_label(q.column_text(1), q.column_text(2)) + ")";
  const ByteView body = q.column_blob(4);
  auto index = decode_clip_index(q.column_blob(3), static_cast<std::int64_t>(body.size()), "index");
  if (!index) {
    problems.push_back({where, index.error().message});
    return;
  }
  check_blob(body.first(static_cast<std::size_t>(index->header_size)), where + " header", problems);
  for (std::size_t i = 0; i < index->blocks.size(); ++i) {
    const IndexedBlock& b = index->blocks[i];
    const std::size_t before = problems.size();
    check_blob(body.subspan(static_cast<std::size_t>(b.offset), static_cast<std::size_t>(b.size)),
               where + " block " + std::to_string(i), problems);
    for (std::size_t p = before; p < problems.size(); ++p) {
      problems[p].what = "stream '" + b.stream + "', frame " + std::to_string(b.first_frame) +
                         ": " + problems[p].what;
    }
  }
  for (const IndexedSegment& g : index->segments) {
    if (g.model_id) uses[{*g.model_id, clip_id}] += 1;
  }
}

// Each row of `sql`: a shared row's id, its clip_count, and the count, lowest and highest rank of
// the clips that use it. Ranks must be 0 to clip_count - 1 (uniqueness is the database's), or
// clips' shares of the row would not add up to it (docs/format.md, "Shares").
Status check_ranks(Connection& c, const std::string& sql, const std::string& what,
                   std::vector<VerifyProblem>& problems) {
  return scan_rows(
      c, sql, "verifying the clip ranks of " + what + "s", problems, [&](Statement& q) {
        const std::int64_t recorded = q.column_int64(1);
        const std::int64_t users = q.column_int64(2);
        const std::string where = what + " " + std::to_string(q.column_int64(0));
        if (recorded != users) {
          problems.push_back({where, "clip_count says " + std::to_string(recorded) + ", " +
                                         std::to_string(users) + " clips use it"});
        } else if (users > 0 && (q.column_int64(3) != 0 || q.column_int64(4) != users - 1)) {
          problems.push_back({where, "its clips' ranks run from " +
                                         std::to_string(q.column_int64(3)) + " to " +
                                         std::to_string(q.column_int64(4)) + ", not 0 to " +
                                         std::to_string(users - 1)});
        }
      });
}

}  // namespace

Result<std::vector<VerifyProblem>> Archive::verify_storage() {
  Connection& c = *c_;
  std::vector<VerifyProblem> problems;
  auto read = Transaction::begin_read(c, "verifying the archive");
  if (!read) return read.error();
  MOCARC_RETURN_IF_ERROR(c.check_integrity(problems));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c, "SELECT id, content_hash, joint_count, definition FROM skeletons ORDER BY id",
      "verifying skeletons", problems, [&](Statement& q) {
        const std::string where = "skeleton " + std::to_string(q.column_int64(0));
        const ByteView definition = q.column_blob(3);
        check_blob(definition, where, problems);
        if (content_hash_hex(definition) != hash_hex(q.column_blob(1))) {
          problems.push_back({where, "content hash does not match the definition"});
        }
        auto skeleton = motion::Skeleton::deserialize(definition);
        if (!skeleton) {
          problems.push_back({where, skeleton.error().message});
        } else if (skeleton->joint_count() != q.column_int64(2)) {
          problems.push_back(
              {where, "joint_count column says " + std::to_string(q.column_int64(2)) +
                          ", the definition has " + std::to_string(skeleton->joint_count())});
        }
      }));
  std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> uses;  // (model, clip): segments
  MOCARC_RETURN_IF_ERROR(
      scan_rows(c,
                "SELECT c.id, col.name, c.name, c.block_index, c.body FROM clips c"
                " LEFT JOIN collections col ON col.id = c.collection_id ORDER BY c.id",
                "verifying clips", problems, [&](Statement& q) { check_clip(q, problems, uses); }));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c, "SELECT model_id, clip_id, segments FROM clip_models ORDER BY clip_id, model_id",
      "verifying which clips use which models", problems, [&](Statement& q) {
        const std::pair<std::int64_t, std::int64_t> key{q.column_int64(0), q.column_int64(1)};
        auto it = uses.find(key);
        const std::int64_t indexed = it == uses.end() ? 0 : it->second;
        if (indexed != q.column_int64(2)) {
          problems.push_back({"clip " + std::to_string(key.second),
                              "clip_models says " + std::to_string(q.column_int64(2)) +
                                  " segments use model " + std::to_string(key.first) +
                                  ", its index says " + std::to_string(indexed)});
        }
        if (it != uses.end()) uses.erase(it);
      }));
  for (const auto& [key, segments] : uses) {
    problems.push_back({"clip " + std::to_string(key.second),
                        "its index names model " + std::to_string(key.first) + " in " +
                            std::to_string(segments) + " segments, clip_models has no row"});
  }
  MOCARC_RETURN_IF_ERROR(
      scan_rows(c, "SELECT id, content_hash, payload FROM models ORDER BY id", "verifying models",
                problems, [&](Statement& q) {
                  const std::string where = "model " + std::to_string(q.column_int64(0));
                  check_blob(q.column_blob(2), where, problems);
                  if (content_hash_hex(q.column_blob(2)) != hash_hex(q.column_blob(1))) {
                    problems.push_back({where, "content hash does not match the payload"});
                  }
                }));
  MOCARC_RETURN_IF_ERROR(check_ranks(
      c,
      "SELECT s.id, s.clip_count, COUNT(c.id), MIN(c.skeleton_rank), MAX(c.skeleton_rank)"
      " FROM skeletons s LEFT JOIN clips c ON c.skeleton_id = s.id"
      " GROUP BY s.id, s.clip_count ORDER BY s.id",
      "skeleton", problems));
  MOCARC_RETURN_IF_ERROR(
      check_ranks(c,
                  "SELECT m.id, m.clip_count, COUNT(u.clip_id), MIN(u.clip_rank), MAX(u.clip_rank)"
                  " FROM models m LEFT JOIN clip_models u ON u.model_id = m.id"
                  " GROUP BY m.id, m.clip_count ORDER BY m.id",
                  "model", problems));
  MOCARC_RETURN_IF_ERROR(verify_search_features(c, problems));
  return problems;
}

}  // namespace mocarc::store
