// Archive::insert_clip and remove_clip: a clip is written in one transaction, one step per
// part (collection, the clip it replaces, skeleton, models, the clip row with its body, the
// rows naming its models, its search features, its claim), so that a failure or a killed
// process never leaves part of a clip. Ingest workers' claims are here too.
#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "core/hash.h"
#include "store/archive.h"
#include "store/archive_rows.h"
#include "store/search_feature_rows.h"

namespace mocarc::store {

namespace {

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status check_new_clip(const NewClip& clip, const std::string& label) {
  const ClipRecord& r = clip.record;
  if (r.collection.empty() || r.name.empty()) {
    return make_error(ErrorCode::kUsage,
                      "clip '" + label + "': a clip needs a collection and a name to be stored");
  }
  for (const NewBlock& b : clip.blocks) {
    if (b.stream.empty() || b.first_frame < 0 || b.frame_count < 0) {
      return make_error(ErrorCode::kUsage, label + ": block of stream '" + b.stream +
                                               "' at frame " + std::to_string(b.first_frame) +
                                               " has no stream name or a negative frame range");
    }
  }
  std::int64_t next_frame = 0;
  for (const NewSegment& g : clip.segments) {
    if (g.first_frame != next_frame || g.frame_count <= 0 ||
        g.model >= static_cast<int>(clip.models.size()) || g.model < -1) {
      return make_error(ErrorCode::kUsage,
                        label + ": segment at frame " + std::to_string(g.first_frame) +
                            " does not follow the one before it or names no stored model");
    }
    next_frame += g.frame_count;
  }
  if (!clip.segments.empty() && next_frame != r.frames) {
    return make_error(ErrorCode::kUsage, label + ": segments cover " + std::to_string(next_frame) +
                                             " of " + std::to_string(r.frames) + " frames");
  }
  return clip.skeleton.validate();
}

// The id of the row `find` selects with `key` bound at ?1, inserted by `insert` first where
// there is none. ON CONFLICT DO NOTHING makes a concurrent writer's row (PostgreSQL) ours.
Result<std::int64_t> find_or_insert(Connection& c, const std::string& find, Statement& insert,
                                    const std::function<void(Statement&)>& bind_key,
                                    const std::string& doing) {
  auto q = c.prepare(find, doing);
  if (!q) return q.error();
  bind_key(*q);
  auto row = q->step();
  if (!row) return row.error();
  if (*row) return q->column_int64(0);
  MOCARC_RETURN_IF_ERROR(insert.run());
  q->reset();
  bind_key(*q);
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_int64(0);
}

Result<std::int64_t> store_collection(Connection& c, const std::string& name,
                                      const std::string& doing) {
  auto insert =
      c.prepare("INSERT INTO collections(name) VALUES (?1) ON CONFLICT(name) DO NOTHING", doing);
  if (!insert) return insert.error();
  insert->bind(1, name);
  return find_or_insert(
      c, "SELECT id FROM collections WHERE name = ?1", *insert,
      [&](Statement& q) { q.bind(1, name); }, doing);
}

Result<std::int64_t> store_skeleton(Connection& c, const motion::Skeleton& skeleton,
                                    const std::string& label, const std::string& doing) {
  const Bytes definition = skeleton.serialize();
  auto framing = check_framing(definition, label + ": skeleton definition");
  if (!framing) return framing.error();
  auto hash = hash_bytes(content_hash_hex(definition), label + ": skeleton");
  if (!hash) return hash.error();
  auto insert = c.prepare(
      "INSERT INTO skeletons(content_hash, joint_count, channel_count, definition)"
      " VALUES (?1, ?2, ?3, ?4) ON CONFLICT(content_hash) DO NOTHING",
      doing);
  if (!insert) return insert.error();
  insert->bind_blob(1, *hash)
      .bind(2, static_cast<std::int64_t>(skeleton.joint_count()))
      .bind(3, static_cast<std::int64_t>(skeleton.channel_count()))
      .bind_blob(4, definition);
  return find_or_insert(
      c, "SELECT id FROM skeletons WHERE content_hash = ?1", *insert,
      [&](Statement& q) { q.bind_blob(1, *hash); }, doing);
}

// A model is stored once by content; a clip reuses one any writer committed.
Result<std::int64_t> store_model(Connection& c, const NewModel& m, std::int64_t skeleton_id,
                                 const std::string& label) {
  if (content_hash_hex(m.payload) != m.content_hash) {
    return make_error(ErrorCode::kUsage,
                      label + ": content hash '" + m.content_hash + "' does not match its payload");
  }
  auto framing = check_framing(m.payload, label);
  if (!framing) return framing.error();
  auto hash = hash_bytes(m.content_hash, label);
  if (!hash) return hash.error();
  auto topology = hash_bytes(m.topology_hash, label + " topology");
  if (!topology) return topology.error();
  const std::string doing = "storing " + label;
  auto insert = c.prepare(
      "INSERT INTO models(skeleton_id, kind, content_hash, topology_hash, components, payload)"
      " VALUES (?1, 'pga', ?2, ?3, ?4, ?5) ON CONFLICT(content_hash) DO NOTHING",
      doing);
  if (!insert) return insert.error();
  insert->bind(1, skeleton_id)
      .bind_blob(2, *hash)
      .bind_blob(3, *topology)
      .bind(4, static_cast<std::int64_t>(m.components))
      .bind_blob(5, m.payload);
  return find_or_insert(
      c, "SELECT id FROM models WHERE content_hash = ?1", *insert,
      [&](Statement& q) { q.bind_blob(1, *hash); }, doing);
}

// The clip's block index and body: the header, then the blocks by stream and first frame.
struct Body {
  Bytes index;
  Bytes body;
};

Result<Body> build_body(const NewClip& clip, const std::vector<std::int64_t>& model_ids,
                        const std::string& label) {
  auto header = check_framing(clip.header, label + ": header");
  if (!header) return header.error();
  std::vector<const NewBlock*> order;
  for (std::size_t i = 0; i < clip.blocks.size(); ++i) {
    const NewBlock& b = clip.blocks[i];
    auto framing =
        check_framing(b.payload, label + ": block " + std::to_string(i) + " (stream '" + b.stream +
                                     "', frame " + std::to_string(b.first_frame) + ")");
    if (!framing) return framing.error();
    order.push_back(&b);
  }
  std::stable_sort(order.begin(), order.end(), [](const NewBlock* a, const NewBlock* b) {
    return a->stream != b->stream ? a->stream < b->stream : a->first_frame < b->first_frame;
  });
  ClipIndex index;
  index.header_size = static_cast<std::int64_t>(clip.header.size());
  if (clip.euler_anchor_bytes < 0 || clip.euler_anchor_bytes > index.header_size) {
    return make_error(ErrorCode::kInvalidInput, label + ": " +
                                                    std::to_string(clip.euler_anchor_bytes) +
                                                    " bytes of Euler anchors in a header of " +
                                                    std::to_string(index.header_size));
  }
  index.euler_anchor_bytes = clip.euler_anchor_bytes;
  Body out;
  out.body = clip.header;
  for (const NewBlock* b : order) {
    index.blocks.push_back({b->stream, b->first_frame, b->frame_count, 0,
                            static_cast<std::int64_t>(b->payload.size())});
    out.body.insert(out.body.end(), b->payload.begin(), b->payload.end());
  }
  for (const NewSegment& g : clip.segments) {
    IndexedSegment s;
    s.frame_count = g.frame_count;
    if (g.model >= 0) s.model_id = model_ids[static_cast<std::size_t>(g.model)];
    s.variant = g.variant;
    index.segments.push_back(std::move(s));
  }
  out.index = encode_clip_index(index);
  return out;
}

// Adds `delta` clips to a shared row's clip_count (skeletons or models) and returns the new count.
// A clip takes rank count - 1 when it comes and gives the last rank back when it goes: the ranks
// stay 0 to count - 1, which makes each clip's share of the row exact with one lookup
// (docs/format.md, "Shares"). The UPDATE locks the row, so concurrent writers take turns.
Result<std::int64_t> count_clips(Connection& c, const char* table, std::int64_t id,
                                 std::int64_t delta, const std::string& doing) {
  auto q = c.prepare(std::string("UPDATE ") + table +
                         " SET clip_count = clip_count + ?2 WHERE id = ?1 RETURNING clip_count",
                     doing);
  if (!q) return q.error();
  q->bind(1, id).bind(2, delta);
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_int64(0);
}

Result<std::int64_t> insert_clip_row(Connection& c, const NewClip& clip, std::int64_t collection_id,
                                     std::int64_t skeleton_id, const Body& body,
                                     const std::string& label, const std::string& doing) {
  const ClipRecord& r = clip.record;
  auto source_hash = hash_bytes(r.source_hash, label + ": source hash");
  if (!source_hash) return source_hash.error();
  std::int64_t ingested_at = unix_now();
  if (!r.ingested_at.empty()) {
    auto parsed = parse_iso_time(r.ingested_at);
    if (!parsed) {
      return make_error(ErrorCode::kUsage, label + ": ingested_at '" + r.ingested_at +
                                               "' is not an ISO 8601 UTC time");
    }
    ingested_at = *parsed;
  }
  auto skeleton_clips = count_clips(c, "skeletons", skeleton_id, 1, doing);
  if (!skeleton_clips) return skeleton_clips.error();
  auto insert = c.prepare(
      "INSERT INTO clips(name, collection_id, skeleton_id, skeleton_rank, frames, frame_time_s,"
      " channels, raw_f32_bytes, source_path, source_format, source_hash, source_bytes, units,"
      " units_detected, codec, codec_variant, error_target_kind, error_target, shell_distance,"
      " tolerance_cap, max_err, mean_err, metric_max_err, distortion, ingested_at, block_index,"
      " body) VALUES (?1, ?2, ?3, ?27, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16,"
      " ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26) RETURNING id",
      doing);
  if (!insert) return insert.error();
  insert->bind(1, r.name)
      .bind(2, collection_id)
      .bind(3, skeleton_id)
      .bind(4, r.frames)
      .bind(5, r.frame_time_s)
      .bind(6, static_cast<std::int64_t>(r.channels))
      .bind(7, r.raw_f32_bytes)
      .bind(8, r.source_path)
      .bind(9, r.source_format)
      .bind_blob(10, *source_hash)
      .bind(11, r.source_bytes)
      .bind(12, r.units)
      .bind(13, std::int64_t{r.units_detected ? 1 : 0})
      .bind(14, r.codec)
      .bind(15, r.codec_variant)
      .bind(16, r.error_target_kind)
      .bind(17, r.error_target)
      .bind(18, r.shell_distance)
      .bind(19, r.tolerance_cap)
      .bind(20, r.max_err)
      .bind(21, r.mean_err)
      .bind(22, r.metric_max_err)
      .bind(23, r.distortion)
      .bind(24, ingested_at)
      .bind_blob(25, body.index)
      .bind_blob(26, body.body)
      .bind(27, *skeleton_clips - 1);
  MOCARC_RETURN_IF_ERROR(insert->step_row());
  return insert->column_int64(0);
}

Status insert_clip_models(Connection& c, std::int64_t clip_id, const NewClip& clip,
                          const std::vector<std::int64_t>& model_ids, const std::string& doing) {
  std::map<std::int64_t, std::int64_t> segments_per_model;
  for (const NewSegment& g : clip.segments) {
    if (g.model >= 0) segments_per_model[model_ids[static_cast<std::size_t>(g.model)]] += 1;
  }
  auto insert = c.prepare(
      "INSERT INTO clip_models(model_id, clip_id, clip_rank, segments) VALUES (?1, ?2, ?3, ?4)",
      doing);
  if (!insert) return insert.error();
  for (const auto& [model, segments] : segments_per_model) {  // by id: locks in one order
    auto model_clips = count_clips(c, "models", model, 1, doing);
    if (!model_clips) return model_clips.error();
    insert->reset();
    insert->bind(1, model).bind(2, clip_id).bind(3, *model_clips - 1).bind(4, segments);
    MOCARC_RETURN_IF_ERROR(insert->run());
  }
  return Status::success();
}

// What a clip refers to, for removing what only it used.
struct ClipRefs {
  std::int64_t id = 0;
  std::int64_t skeleton_id = 0;
  std::int64_t collection_id = 0;
  std::int64_t skeleton_rank = 0;
  std::map<std::int64_t, std::int64_t> models;  // id: the clip's rank among the model's clips
};

Result<std::optional<ClipRefs>> clip_refs(Connection& c, std::string_view where,
                                          const std::function<void(Statement&)>& bind,
                                          const std::string& doing) {
  auto q = c.prepare(
      "SELECT id, skeleton_id, collection_id, skeleton_rank FROM clips WHERE " + std::string(where),
      doing);
  if (!q) return q.error();
  bind(*q);
  auto row = q->step();
  if (!row) return row.error();
  if (!*row) return std::optional<ClipRefs>();
  ClipRefs refs{q->column_int64(0), q->column_int64(1), q->column_int64(2), q->column_int64(3), {}};
  auto models = c.prepare("SELECT model_id, clip_rank FROM clip_models WHERE clip_id = ?1", doing);
  if (!models) return models.error();
  models->bind(1, refs.id);
  while (true) {
    auto next = models->step();
    if (!next) return next.error();
    if (!*next) break;
    refs.models.emplace(models->column_int64(0), models->column_int64(1));
  }
  return std::optional<ClipRefs>(std::move(refs));
}

// Deletes the clip's skeleton, models and collection where nothing refers to them any more.
Status delete_orphans(Connection& c, const ClipRefs& refs, bool collection) {
  std::set<std::int64_t> skeletons{refs.skeleton_id};
  auto model_skeleton = c.prepare("SELECT skeleton_id FROM models WHERE id = ?1",
                                  "finding the skeletons of unused models");
  if (!model_skeleton) return model_skeleton.error();
  auto drop_model = c.prepare(
      "DELETE FROM models WHERE id = ?1 AND NOT EXISTS"
      " (SELECT 1 FROM clip_models WHERE model_id = ?1)",
      "deleting unused models");
  if (!drop_model) return drop_model.error();
  for (const auto& [id, rank] : refs.models) {
    model_skeleton->reset();
    model_skeleton->bind(1, id);
    auto row = model_skeleton->step();
    if (!row) return row.error();
    if (*row) skeletons.insert(model_skeleton->column_int64(0));
    drop_model->reset();
    drop_model->bind(1, id);
    MOCARC_RETURN_IF_ERROR(drop_model->run());
  }
  auto drop_skeleton = c.prepare(
      "DELETE FROM skeletons WHERE id = ?1"
      " AND NOT EXISTS (SELECT 1 FROM clips WHERE skeleton_id = ?1)"
      " AND NOT EXISTS (SELECT 1 FROM models WHERE skeleton_id = ?1)",
      "deleting unused skeletons");
  if (!drop_skeleton) return drop_skeleton.error();
  for (std::int64_t id : skeletons) {
    drop_skeleton->reset();
    drop_skeleton->bind(1, id);
    MOCARC_RETURN_IF_ERROR(drop_skeleton->run());
  }
  if (!collection) return Status::success();
  auto drop_collection = c.prepare(
      "DELETE FROM collections WHERE id = ?1"
      " AND NOT EXISTS (SELECT 1 FROM clips WHERE collection_id = ?1)",
      "deleting an empty collection");
  if (!drop_collection) return drop_collection.error();
  drop_collection->bind(1, refs.collection_id);
  return drop_collection->run();
}

// Moves the last-ranked clip of a shared row into the rank the removed clip leaves (no move when
// the removed clip was the last).
Status move_last_rank(Connection& c, const char* sql, std::int64_t row_id, std::int64_t rank,
                      std::int64_t last, const std::string& doing) {
  if (rank == last) return Status::success();
  auto move = c.prepare(sql, doing);
  if (!move) return move.error();
  move->bind(1, rank).bind(2, row_id).bind(3, last);
  return move->run();
}

Status delete_clip(Connection& c, const ClipRefs& refs, const std::string& doing) {
  // Skeleton, then models by id: the order insert_clip locks them in.
  auto skeleton_last = count_clips(c, "skeletons", refs.skeleton_id, -1, doing);
  if (!skeleton_last) return skeleton_last.error();
  std::map<std::int64_t, std::int64_t> model_last;
  for (const auto& [id, rank] : refs.models) {
    auto last = count_clips(c, "models", id, -1, doing);
    if (!last) return last.error();
    model_last[id] = *last;
  }
  // clip_models and search_features go by cascade.
  auto drop = c.prepare("DELETE FROM clips WHERE id = ?1", doing);
  if (!drop) return drop.error();
  drop->bind(1, refs.id);
  MOCARC_RETURN_IF_ERROR(drop->run());
  MOCARC_RETURN_IF_ERROR(move_last_rank(
      c, "UPDATE clips SET skeleton_rank = ?1 WHERE skeleton_id = ?2 AND skeleton_rank = ?3",
      refs.skeleton_id, refs.skeleton_rank, *skeleton_last, doing));
  for (const auto& [id, rank] : refs.models) {
    MOCARC_RETURN_IF_ERROR(move_last_rank(
        c, "UPDATE clip_models SET clip_rank = ?1 WHERE model_id = ?2 AND clip_rank = ?3", id, rank,
        model_last[id], doing));
  }
  return Status::success();
}

}  // namespace

Result<std::int64_t> Archive::insert_clip(const NewClip& clip, bool replace) {
  Connection& c = *c_;
  const ClipRecord& r = clip.record;
  const std::string label = clip_label(r.collection, r.name);
  MOCARC_RETURN_IF_ERROR(check_new_clip(clip, label));
  const std::string doing = "inserting clip " + label;
  auto tx = Transaction::begin(c, doing);
  if (!tx) return tx.error();

  auto collection_id = store_collection(c, r.collection, doing);
  if (!collection_id) return collection_id.error();
  auto replaced = clip_refs(
      c, "collection_id = ?1 AND name = ?2",
      [&](Statement& q) { q.bind(1, *collection_id).bind(2, r.name); }, doing);
  if (!replaced) return replaced.error();
  if (replaced->has_value()) {
    if (!replace) {
      return make_error(ErrorCode::kConflict, "clip '" + label + "' is already archived (id " +
                                                  std::to_string((*replaced)->id) +
                                                  "); replace it to store it again");
    }
    MOCARC_RETURN_IF_ERROR(delete_clip(c, **replaced, doing));
  }
  auto skeleton_id = store_skeleton(c, clip.skeleton, label, doing);
  if (!skeleton_id) return skeleton_id.error();
  std::vector<std::int64_t> model_ids;
  for (std::size_t i = 0; i < clip.models.size(); ++i) {
    auto id = store_model(c, clip.models[i], *skeleton_id, label + ": model " + std::to_string(i));
    if (!id) return id.error();
    model_ids.push_back(*id);
  }
  auto body = build_body(clip, model_ids, label);
  if (!body) return body.error();
  auto clip_id = insert_clip_row(c, clip, *collection_id, *skeleton_id, *body, label, doing);
  if (!clip_id) return clip_id.error();
  MOCARC_RETURN_IF_ERROR(insert_clip_models(c, *clip_id, clip, model_ids, doing));
  if (clip.search_features) {
    MOCARC_RETURN_IF_ERROR(insert_search_features(c, *clip_id, *clip.search_features, label));
  }
  auto unclaim = c.prepare("DELETE FROM ingest_claims WHERE collection = ?1 AND name = ?2", doing);
  if (!unclaim) return unclaim.error();
  unclaim->bind(1, r.collection).bind(2, r.name);
  MOCARC_RETURN_IF_ERROR(unclaim->run());
  // What the replaced clip alone used (the new clip may share its skeleton: then it stays).
  if (replaced->has_value()) MOCARC_RETURN_IF_ERROR(delete_orphans(c, **replaced, false));
  MOCARC_RETURN_IF_ERROR(tx->commit());
  return *clip_id;
}

Status Archive::remove_clip(std::int64_t clip_id) {
  Connection& c = *c_;
  const std::string doing = "removing clip " + std::to_string(clip_id);
  auto tx = Transaction::begin(c, doing);
  if (!tx) return tx.error();
  auto refs = clip_refs(
      c, "id = ?1", [&](Statement& q) { q.bind(1, clip_id); }, doing);
  if (!refs) return refs.error();
  if (!refs->has_value())
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  MOCARC_RETURN_IF_ERROR(delete_clip(c, **refs, doing));
  MOCARC_RETURN_IF_ERROR(delete_orphans(c, **refs, true));
  return tx->commit();
}

Result<bool> Archive::claim_source(const std::string& collection, const std::string& name,
                                   const std::string& worker, std::int64_t lease_s) {
  const std::string doing = "claiming " + clip_label(collection, name);
  const std::int64_t now = unix_now();
  auto tx = Transaction::begin(*c_, doing);
  if (!tx) return tx.error();
  // An expired claim (its worker died) or this worker's own is taken over; a live one is not.
  auto q = c_->prepare(
      "INSERT INTO ingest_claims(collection, name, worker, expires_at) VALUES (?1, ?2, ?3, ?4)"
      " ON CONFLICT(collection, name) DO UPDATE SET worker = excluded.worker,"
      " expires_at = excluded.expires_at"
      " WHERE ingest_claims.expires_at < ?5 OR ingest_claims.worker = excluded.worker"
      " RETURNING worker",
      doing);
  if (!q) return q.error();
  q->bind(1, collection).bind(2, name).bind(3, worker).bind(4, now + lease_s).bind(5, now);
  auto row = q->step();
  if (!row) return row.error();
  const bool ours = *row;
  q->reset();
  MOCARC_RETURN_IF_ERROR(tx->commit());
  return ours;
}

Status Archive::release_claim(const std::string& collection, const std::string& name,
                              const std::string& worker) {
  auto q =
      c_->prepare("DELETE FROM ingest_claims WHERE collection = ?1 AND name = ?2 AND worker = ?3",
                  "releasing the claim on " + clip_label(collection, name));
  if (!q) return q.error();
  q->bind(1, collection).bind(2, name).bind(3, worker);
  return q->run();
}

}  // namespace mocarc::store
