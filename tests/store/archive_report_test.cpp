// Archive::report() (src/store/archive_report.cpp): every byte of the file accounted for, the
// breakdowns adding up to the totals, model sharing, rankings and error distributions.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/blob.h"
#include "core/hash.h"
#include "store/archive.h"
#include "store/store_fixtures.h"
#include "support/test_support.h"

namespace mocarc::store {
namespace {

using motion::ChannelType;
using motion::Joint;
using motion::Skeleton;

using testing::chain_skeleton;
using testing::framed;

NewModel model(std::size_t size, std::uint8_t seed) {
  NewModel m;
  m.payload = framed(BlobKind::kPoseModel, size, seed);
  m.content_hash = content_hash_hex(m.payload);
  m.topology_hash = content_hash_hex(std::string_view("topology"));
  m.components = 4;
  return m;
}

// A clip of `frames` frames whose streams "root" and "residuals" have one block per 10 frames.
NewClip clip_of(const std::string& collection, const std::string& name, const Skeleton& skeleton,
                std::int64_t frames) {
  NewClip clip;
  ClipRecord& r = clip.record;
  r.collection = collection;
  r.name = name;
  r.source_path = collection + "/" + name + ".bvh";
  r.source_format = "bvh";
  r.source_hash = content_hash_hex(std::string_view(collection + name));
  r.source_bytes = 5000 + 100 * frames;
  r.frames = frames;
  r.frame_time_s = 1.0 / 30.0;
  r.channels = skeleton.channel_count();
  r.raw_f32_bytes = 4 * r.channels * frames;
  r.codec = "pga";
  r.error_target_kind = "tolerance";
  r.error_target = 0.5;
  r.max_err = 0.25;
  r.metric_max_err = 0.25;
  r.mean_err = 0.1;
  r.distortion = 2.0;
  clip.skeleton = skeleton;
  clip.header = framed(BlobKind::kPgaHeader, 30, 1);
  for (std::int64_t first = 0; first < frames; first += 10) {
    const std::int64_t count = std::min<std::int64_t>(10, frames - first);
    for (const char* stream : {"root", "residuals"}) {
      NewBlock b;
      b.stream = stream;
      b.first_frame = first;
      b.frame_count = count;
      b.payload = framed(BlobKind::kPgaBlock, static_cast<std::size_t>(20 + count + frames),
                         static_cast<std::uint8_t>(first));
      clip.blocks.push_back(std::move(b));
    }
  }
  return clip;
}

std::int64_t insert_or_die(Archive& archive, const NewClip& clip) {
  auto id = archive.insert_clip(clip, false);
  EXPECT_TRUE(id.ok()) << id.error().message;
  return id ? *id : -1;
}

StorageReport report_or_die(Archive& archive, const ReportOptions& options = {}) {
  auto report = archive.report(options);
  EXPECT_TRUE(report.ok()) << report.error().message;
  return report ? *report : StorageReport{};
}

std::int64_t payload_parts(const StorageReport& r) {
  std::int64_t sum = r.header_bytes + r.skeleton_bytes + r.metadata_bytes + r.model_bytes;
  for (const StreamUsage& s : r.streams) sum += s.bytes;
  return sum;
}

// The nearest-rank percentile, computed here independently of the report.
double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  std::size_t rank = 1;
  while (static_cast<double>(rank) < p * static_cast<double>(values.size())) ++rank;
  return values[rank - 1];
}

class ArchiveReport : public ::testing::Test {
 protected:
  void SetUp() override { reopen(); }
  void reopen() {
    archive_.reset();
    auto archive = Archive::open(path_);
    ASSERT_TRUE(archive.ok()) << archive.error().message;
    archive_ = std::move(*archive);
  }
  // Three collections over two skeletons, with clips of different lengths and targets.
  void fill() {
    const Skeleton small = chain_skeleton(4), large = chain_skeleton(9, 2.0);
    NewClip a = clip_of("cmu", "walk", large, 40);
    NewClip b = clip_of("cmu", "run", large, 25);
    b.record.max_err = b.record.metric_max_err = 0.45;  // 0.9 of its tolerance
    NewClip c = clip_of("bandai", "dash", small, 60);
    c.record.error_target_kind = "distortion";
    c.record.error_target = 5.0;
    c.record.distortion = 4.9;  // 0.98 of its target: the worst
    NewClip d = clip_of("xia", "angry", small, 12);
    d.record.max_err = d.record.metric_max_err = 0.05;
    for (const NewClip* clip : {&a, &b, &c, &d}) inserted_.push_back(*clip);
    for (const NewClip& clip : inserted_) ids_.push_back(insert_or_die(*archive_, clip));
  }
  test::TempDir dir_;
  std::string path_ = (dir_ / "report.db").string();
  std::unique_ptr<Archive> archive_;
  std::vector<NewClip> inserted_;
  std::vector<std::int64_t> ids_;
};

TEST_F(ArchiveReport, PartsAddUpToTheFileSizeAfterACheckpoint) {
  fill();
  // Closing the last connection checkpoints the WAL into the main file.
  reopen();
  const StorageReport r = report_or_die(*archive_);
  ASSERT_EQ(r.clips, 4);
  EXPECT_EQ(r.sqlite.wal_file_bytes, 0);
  EXPECT_EQ(r.db_file_bytes, r.sqlite.main_file_bytes);
  EXPECT_EQ(r.db_file_bytes, static_cast<std::int64_t>(std::filesystem::file_size(path_)));
  EXPECT_EQ(r.sqlite.main_file_bytes, r.sqlite.page_count * r.sqlite.page_size);

  // Payloads and SQLite's overhead make up the file, to the byte.
  EXPECT_GT(r.sqlite_overhead_bytes, 0);
  EXPECT_EQ(payload_parts(r) + r.sqlite_overhead_bytes, r.db_file_bytes);
  // And the payloads are what the clips' stored bytes count.
  EXPECT_EQ(payload_parts(r), r.stored_bytes);

  // dbstat (Debian's SQLite has it) accounts for every page by b-tree.
  ASSERT_TRUE(r.sqlite.dbstat) << "this SQLite has no dbstat table";
  std::int64_t btree_bytes = 0, btree_pages = 0;
  std::map<std::string, SqliteBtreeUsage> by_name;
  for (const SqliteBtreeUsage& b : r.sqlite.btrees) {
    btree_bytes += b.bytes;
    btree_pages += b.pages;
    EXPECT_EQ(b.bytes, b.pages * r.sqlite.page_size) << b.name;
    EXPECT_LE(b.payload_bytes + b.unused_bytes, b.bytes) << b.name;
    by_name[b.name] = b;
  }
  EXPECT_EQ(r.sqlite.other_pages, 0);
  EXPECT_EQ(btree_pages + r.sqlite.freelist_pages, r.sqlite.page_count);
  EXPECT_EQ(btree_bytes + r.sqlite.freelist_pages * r.sqlite.page_size, r.db_file_bytes);
  // The clips table's records hold the bodies: headers and block payloads (plus the other
  // columns).
  std::int64_t block_bytes = 0;
  for (const StreamUsage& s : r.streams) block_bytes += s.bytes;
  ASSERT_TRUE(by_name.count("clips"));
  EXPECT_GT(by_name["clips"].payload_bytes, block_bytes + r.header_bytes);
  EXPECT_FALSE(by_name["clips"].index);
  ASSERT_TRUE(by_name.count("sqlite_autoindex_clips_1"));
  EXPECT_TRUE(by_name["sqlite_autoindex_clips_1"].index);
}

// The codec's Euler anchors are a section of its header that the report counts as a stream of
// their own; a count past the header is refused.
TEST_F(ArchiveReport, EulerAnchorsAreAStreamCarvedOutOfTheHeader) {
  NewClip a = clip_of("cmu", "walk", chain_skeleton(4), 40);
  a.euler_anchor_bytes = 7;
  const std::int64_t id = insert_or_die(*archive_, a);
  ReportOptions options;
  options.clip_id = id;
  const StorageReport r = report_or_die(*archive_, options);
  std::map<std::string, StreamUsage> streams;
  for (const StreamUsage& s : r.streams) streams[s.stream] = s;
  ASSERT_TRUE(streams.count("euler_anchors"));
  EXPECT_EQ(streams["euler_anchors"].bytes, 7);
  EXPECT_EQ(r.header_bytes, static_cast<std::int64_t>(a.header.size()) - 7 + r.index_bytes);
  EXPECT_EQ(payload_parts(r), r.stored_bytes);
  ASSERT_TRUE(r.clip.has_value());
  EXPECT_EQ(r.clip->header_bytes, r.header_bytes);
  auto loaded = archive_->load_clip(id, 0, 0);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->euler_anchor_bytes, 7);

  NewClip b = clip_of("cmu", "run", chain_skeleton(4), 20);
  b.euler_anchor_bytes = static_cast<std::int64_t>(b.header.size()) + 1;
  auto refused = archive_->insert_clip(b, false);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("bytes of Euler anchors in a header of"),
            std::string::npos)
      << refused.error().message;
}

TEST_F(ArchiveReport, PartsStillAddUpWithFreePagesAndAPendingWal) {
  fill();
  // Removing a large clip frees pages; the WAL holds the change until a checkpoint.
  NewClip big = clip_of("cmu", "long", chain_skeleton(9, 2.0), 3000);
  const std::int64_t big_id = insert_or_die(*archive_, big);
  reopen();
  ASSERT_TRUE(archive_->remove_clip(big_id).ok());
  const StorageReport pending = report_or_die(*archive_);
  EXPECT_GT(pending.sqlite.wal_file_bytes, 0);
  EXPECT_GT(pending.sqlite.freelist_pages, 0);
  EXPECT_EQ(pending.db_file_bytes, pending.sqlite.main_file_bytes + pending.sqlite.wal_file_bytes);
  EXPECT_EQ(payload_parts(pending) + pending.sqlite_overhead_bytes, pending.db_file_bytes);
  EXPECT_EQ(payload_parts(pending), pending.stored_bytes);

  reopen();
  const StorageReport after = report_or_die(*archive_);
  EXPECT_EQ(after.sqlite.wal_file_bytes, 0);
  EXPECT_EQ(after.sqlite.main_file_bytes, after.sqlite.page_count * after.sqlite.page_size);
  EXPECT_EQ(payload_parts(after) + after.sqlite_overhead_bytes, after.db_file_bytes);
  EXPECT_EQ(after.stored_bytes, pending.stored_bytes);
}

TEST_F(ArchiveReport, SkeletonAndCollectionFiguresAddUpToTheTotals) {
  fill();
  const StorageReport r = report_or_die(*archive_);
  ASSERT_EQ(r.collections.size(), 3u);
  ASSERT_EQ(r.skeleton_usage.size(), 2u);
  {
    std::int64_t clips = 0, frames = 0, raw = 0, stored = 0, source = 0;
    for (const CollectionUsage& c : r.collections) {
      clips += c.clips;
      frames += c.frames;
      raw += c.raw_f32_bytes;
      stored += c.stored_bytes;
      source += c.source_bytes;
    }
    EXPECT_EQ(clips, r.clips);
    EXPECT_EQ(frames, r.frames);
    EXPECT_EQ(raw, r.raw_f32_bytes);
    EXPECT_EQ(stored, r.stored_bytes);
    EXPECT_EQ(source, r.source_bytes);
  }
  std::int64_t clips = 0, frames = 0, raw = 0, stored = 0, definitions = 0;
  for (const SkeletonUsage& s : r.skeleton_usage) {
    clips += s.clips;
    frames += s.frames;
    raw += s.raw_f32_bytes;
    stored += s.stored_bytes;
    definitions += s.definition_bytes;
  }
  EXPECT_EQ(clips, r.clips);
  EXPECT_EQ(frames, r.frames);
  EXPECT_EQ(raw, r.raw_f32_bytes);
  EXPECT_EQ(stored, r.stored_bytes);
  EXPECT_EQ(definitions, r.skeleton_bytes);

  // Each skeleton's figures are those of its clips.
  auto clip_list = archive_->list_clips(std::nullopt);
  ASSERT_TRUE(clip_list.ok());
  for (const SkeletonUsage& s : r.skeleton_usage) {
    std::int64_t its_clips = 0, its_frames = 0, its_stored = 0;
    for (const ClipRecord& c : *clip_list) {
      if (c.skeleton_id != s.skeleton_id) continue;
      ++its_clips;
      its_frames += c.frames;
      its_stored += c.stored_bytes;
      EXPECT_EQ(c.joints, s.joints);
    }
    EXPECT_EQ(s.clips, its_clips);
    EXPECT_EQ(s.frames, its_frames);
    EXPECT_EQ(s.stored_bytes, its_stored);
  }
  EXPECT_LT(r.skeleton_usage[0].skeleton_id, r.skeleton_usage[1].skeleton_id);
}

TEST_F(ArchiveReport, TopAndWorstClipsAndErrorDistributions) {
  fill();
  ReportOptions options;
  options.top = 2;
  const StorageReport r = report_or_die(*archive_, options);

  // Top: the largest stored bytes first, at most `top`.
  auto clip_list = archive_->list_clips(std::nullopt);
  ASSERT_TRUE(clip_list.ok());
  std::vector<ClipRecord> by_size = *clip_list;
  std::sort(by_size.begin(), by_size.end(), [](const ClipRecord& a, const ClipRecord& b) {
    return a.stored_bytes > b.stored_bytes;
  });
  ASSERT_EQ(r.top_clips.size(), 2u);
  EXPECT_EQ(r.top_clips[0].id, by_size[0].id);
  EXPECT_EQ(r.top_clips[1].id, by_size[1].id);
  EXPECT_GE(r.top_clips[0].stored_bytes, r.top_clips[1].stored_bytes);

  // Worst: the highest share of the clip's own target, whatever its kind.
  ASSERT_EQ(r.worst_clips.size(), 2u);
  EXPECT_EQ(r.worst_clips[0].name, "dash");
  EXPECT_EQ(r.worst_clips[1].name, "run");
  EXPECT_DOUBLE_EQ(target_use(r.worst_clips[0]),
                   inserted_[2].record.distortion / inserted_[2].record.error_target);
  EXPECT_DOUBLE_EQ(target_use(r.worst_clips[1]),
                   inserted_[1].record.max_err / inserted_[1].record.error_target);

  // Targets by kind and value, and the distributions of what the clips achieved.
  ASSERT_EQ(r.errors.targets.size(), 2u);
  EXPECT_EQ(r.errors.targets[0].kind, "distortion");
  EXPECT_EQ(r.errors.targets[0].clips, 1);
  EXPECT_EQ(r.errors.targets[1].kind, "tolerance");
  EXPECT_DOUBLE_EQ(r.errors.targets[1].value, 0.5);
  EXPECT_EQ(r.errors.targets[1].clips, 3);
  std::vector<double> max_err, tolerance_use;
  for (const NewClip& c : inserted_) {
    max_err.push_back(c.record.max_err);
    if (c.record.error_target_kind == "tolerance")
      tolerance_use.push_back(c.record.max_err / c.record.error_target);
  }
  EXPECT_EQ(r.errors.max_err.count, 4);
  EXPECT_DOUBLE_EQ(r.errors.max_err.min, *std::min_element(max_err.begin(), max_err.end()));
  EXPECT_DOUBLE_EQ(r.errors.max_err.max, *std::max_element(max_err.begin(), max_err.end()));
  EXPECT_DOUBLE_EQ(r.errors.max_err.median, percentile(max_err, 0.5));
  EXPECT_DOUBLE_EQ(r.errors.max_err.p90, percentile(max_err, 0.9));
  EXPECT_EQ(r.errors.tolerance_use.count, 3);
  EXPECT_DOUBLE_EQ(r.errors.tolerance_use.median, percentile(tolerance_use, 0.5));
  EXPECT_EQ(r.errors.distortion_use.count, 1);
  EXPECT_EQ(r.errors.distortion.count, 4);

  options.top = 0;
  const StorageReport none = report_or_die(*archive_, options);
  EXPECT_TRUE(none.top_clips.empty());
  EXPECT_TRUE(none.worst_clips.empty());
}

// metadata_bytes is measured: the records of the clips table, as dbstat counts them, are the
// headers (with the block indexes), the block payloads and every clip's metadata to the byte, with
// clip ids, names and texts of different sizes (and 300 clips, so that ids pass 255).
TEST_F(ArchiveReport, MetadataIsTheRecordBytesOfEachClipsRows) {
  const Skeleton s = chain_skeleton(6);
  const NewModel walk = model(300, 1);
  for (int i = 0; i < 300; ++i) {
    NewClip c = clip_of(i % 2 ? "cmu" : "bandai",
                        "clip_" + std::string(i % 7, 'x') + std::to_string(i), s, 20 + i % 50);
    c.record.max_err = 0.001 * i;  // reals with and without a fractional part
    c.record.shell_distance = i % 5 ? 0.0 : 3.0 * 0.45 / 2.54;
    c.record.metric_max_err = 0.002 * i;
    c.record.tolerance_cap = i % 6 ? 0.0 : 0.25;
    c.record.error_target = i % 3 ? 0.5 : 1.0;
    if (i % 4 == 0) {
      c.models = {walk};
      c.segments = {{0, 10, 0, "coefficients k=4"}, {10, c.record.frames - 10, -1, "k=0"}};
    }
    insert_or_die(*archive_, c);
  }
  reopen();
  const StorageReport r = report_or_die(*archive_);
  ASSERT_TRUE(r.sqlite.dbstat) << "this SQLite has no dbstat table";
  std::map<std::string, std::int64_t> records;
  for (const SqliteBtreeUsage& b : r.sqlite.btrees) records[b.name] = b.payload_bytes;
  std::int64_t block_bytes = 0;
  for (const StreamUsage& st : r.streams) block_bytes += st.bytes;
  EXPECT_EQ(records["clips"], r.header_bytes + block_bytes + r.metadata_bytes);
}

// Clips whose NewClip names the same model content share one stored model.
TEST_F(ArchiveReport, ModelSharingFiguresAndAClipsDetail) {
  const Skeleton s = chain_skeleton(6);
  const NewModel walk = model(300, 1), turn = model(120, 2), own = model(200, 3);
  NewClip a = clip_of("cmu", "walk_a", s, 30);
  a.models = {walk};
  a.segments = {{0, 30, 0, "coefficients k=4"}};
  NewClip b = clip_of("cmu", "walk_b", s, 20);
  b.models = {walk};
  b.segments = {{0, 20, 0, "coefficients k=4"}};
  // Three segments: walk, turn, walk again.
  NewClip c = clip_of("xia", "walk_turn", s, 50);
  c.models = {walk, turn};
  c.segments = {{0, 20, 0, "coefficients k=4"}, {20, 10, 1, "ik k=4"}, {30, 20, 0, "ik k=4"}};
  NewClip d = clip_of("xia", "kick", s, 20);
  d.models = {own};
  d.segments = {{0, 20, 0, "coefficients k=4"}};
  NewClip e = clip_of("xia", "plain", s, 10);  // no model, no segment rows
  const std::int64_t c_id = [&] {
    insert_or_die(*archive_, a);
    insert_or_die(*archive_, b);
    const std::int64_t id = insert_or_die(*archive_, c);
    insert_or_die(*archive_, d);
    insert_or_die(*archive_, e);
    return id;
  }();
  const auto bytes_of = [](const NewModel& m) {
    return static_cast<std::int64_t>(m.payload.size());
  };

  ReportOptions options;
  options.clip_id = c_id;
  reopen();
  const StorageReport r = report_or_die(*archive_, options);
  const ModelSharing& m = r.model_sharing;
  EXPECT_EQ(m.models, 3);
  EXPECT_EQ(m.model_bytes, bytes_of(walk) + bytes_of(turn) + bytes_of(own));
  EXPECT_EQ(r.model_bytes, m.model_bytes);
  EXPECT_EQ(m.segments, 6);
  EXPECT_EQ(m.segments_with_model, 6);
  EXPECT_EQ(m.shared_models, 1);
  EXPECT_EQ(m.clips_per_model_min, 1);
  EXPECT_EQ(m.clips_per_model_max, 3);
  EXPECT_DOUBLE_EQ(m.clips_per_model_mean, (3.0 + 1.0 + 1.0) / 3.0);
  // One model per clip would have stored `walk` twice more.
  EXPECT_EQ(m.bytes_saved_estimate, 2 * bytes_of(walk));
  ASSERT_EQ(m.most_shared.size(), 3u);
  EXPECT_EQ(m.most_shared[0].clips, 3);
  EXPECT_EQ(m.most_shared[0].segments, 4);
  EXPECT_EQ(m.most_shared[0].bytes, bytes_of(walk));
  EXPECT_EQ(m.most_shared[0].components, 4);
  // Model payloads are part of the stored bytes (each clip's share) and of the file.
  EXPECT_EQ(payload_parts(r), r.stored_bytes);
  EXPECT_EQ(payload_parts(r) + r.sqlite_overhead_bytes, r.db_file_bytes);

  // The clip's detail: its blocks by stream, its segments, its models.
  ASSERT_TRUE(r.clip.has_value());
  const ClipDetail& detail = *r.clip;
  EXPECT_EQ(detail.record.id, c_id);
  EXPECT_EQ(detail.record.name, "walk_turn");
  EXPECT_GT(detail.index_bytes, 0);
  EXPECT_EQ(detail.header_bytes, static_cast<std::int64_t>(c.header.size()) + detail.index_bytes);
  ASSERT_EQ(detail.streams.size(), 2u);
  std::map<std::string, std::int64_t> stream_bytes;
  for (const NewBlock& block : c.blocks)
    stream_bytes[block.stream] += static_cast<std::int64_t>(block.payload.size());
  std::int64_t own_bytes = detail.header_bytes + detail.metadata_bytes;
  for (const StreamUsage& st : detail.streams) {
    EXPECT_EQ(st.blocks, 5) << st.stream;
    EXPECT_EQ(st.bytes, stream_bytes[st.stream]) << st.stream;
    own_bytes += st.bytes;
  }
  // What is not its own rows is its share of the skeleton and of its two models.
  EXPECT_EQ(own_bytes + detail.shared_bytes, detail.record.stored_bytes);
  EXPECT_GT(detail.shared_bytes, 0);
  ASSERT_EQ(detail.segments.size(), 3u);
  std::int64_t next = 0, segment_block_bytes = 0;
  for (std::size_t i = 0; i < detail.segments.size(); ++i) {
    const SegmentUsage& g = detail.segments[i];
    EXPECT_EQ(g.first_frame, c.segments[i].first_frame);
    EXPECT_EQ(g.frame_count, c.segments[i].frame_count);
    EXPECT_EQ(g.variant, c.segments[i].variant);
    ASSERT_TRUE(g.model_id.has_value());
    EXPECT_EQ(g.first_frame, next);
    next += g.frame_count;
    segment_block_bytes += g.block_bytes;
  }
  EXPECT_EQ(next, c.record.frames);
  EXPECT_EQ(segment_block_bytes, stream_bytes["root"] + stream_bytes["residuals"]);
  EXPECT_EQ(detail.segments[0].model_id, detail.segments[2].model_id);
  EXPECT_NE(detail.segments[0].model_id, detail.segments[1].model_id);
  ASSERT_EQ(detail.models.size(), 2u);
  for (const ModelUsage& u : detail.models) {
    if (u.model_id == *detail.segments[0].model_id) {
      EXPECT_EQ(u.clips, 3);
      EXPECT_EQ(u.bytes, bytes_of(walk));
    } else {
      EXPECT_EQ(u.model_id, *detail.segments[1].model_id);
      EXPECT_EQ(u.clips, 1);
      EXPECT_EQ(u.bytes, bytes_of(turn));
    }
  }
}

// Blocks that hold several streams are reported by section, through the caller's splitter.
TEST_F(ArchiveReport, SplitStreamsAreReportedBySection) {
  fill();
  const StorageReport whole = report_or_die(*archive_);
  ReportOptions options;
  options.clip_id = ids_[0];
  // "root" blobs: their framing, then a section shared with the "residuals" stream's name.
  options.split_streams["root"] = [](ByteView blob) -> Result<std::vector<StreamSection>> {
    const auto size = static_cast<std::int64_t>(blob.size());
    const auto framing = static_cast<std::int64_t>(kBlobHeaderBytes);
    return std::vector<StreamSection>{{"framing", framing}, {"residuals", size - framing}};
  };
  // A splitter that fails, and one whose sections do not add up: those blocks stay whole.
  options.split_streams["residuals"] = [](ByteView) -> Result<std::vector<StreamSection>> {
    return make_error(ErrorCode::kCorrupt, "not a blob this splitter reads");
  };
  const StorageReport split = report_or_die(*archive_, options);
  std::map<std::string, StreamUsage> before, after;
  for (const StreamUsage& s : whole.streams) before[s.stream] = s;
  for (const StreamUsage& s : split.streams) after[s.stream] = s;
  ASSERT_EQ(before.size(), 2u);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after["framing"].blocks, before["root"].blocks);
  EXPECT_EQ(after["framing"].bytes,
            before["root"].blocks * static_cast<std::int64_t>(kBlobHeaderBytes));
  EXPECT_EQ(after["residuals"].blocks, before["residuals"].blocks + before["root"].blocks);
  EXPECT_EQ(after["residuals"].bytes,
            before["residuals"].bytes + before["root"].bytes - after["framing"].bytes);
  EXPECT_EQ(payload_parts(split), payload_parts(whole));
  EXPECT_EQ(payload_parts(split) + split.sqlite_overhead_bytes, split.db_file_bytes);
  // The clip's detail is split the same way.
  ASSERT_TRUE(split.clip.has_value());
  ASSERT_EQ(split.clip->streams.size(), 2u);
  EXPECT_EQ(split.clip->streams[0].stream, "framing");
  EXPECT_EQ(split.clip->streams[1].stream, "residuals");

  options.split_streams["root"] = [](ByteView) -> Result<std::vector<StreamSection>> {
    return std::vector<StreamSection>{{"too_few", 1}};
  };
  const StorageReport kept = report_or_die(*archive_, options);
  ASSERT_EQ(kept.streams.size(), 2u);
  EXPECT_EQ(kept.streams[0].stream, "residuals");
  EXPECT_EQ(kept.streams[0].bytes, before["residuals"].bytes);
  EXPECT_EQ(kept.streams[1].stream, "root");
  EXPECT_EQ(kept.streams[1].bytes, before["root"].bytes);
}

TEST_F(ArchiveReport, UnknownClipDetailIsNotFound) {
  fill();
  ReportOptions options;
  options.clip_id = 987654;
  auto r = archive_->report(options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find("987654"), std::string::npos);
  // The read transaction was closed: the archive still takes writes.
  insert_or_die(*archive_, clip_of("cmu", "after", chain_skeleton(3), 5));
}

TEST(ArchiveReportMemory, AnArchiveInMemoryHasNoFileAndNoOverhead) {
  auto archive = Archive::open(":memory:");
  ASSERT_TRUE(archive.ok()) << archive.error().message;
  insert_or_die(**archive, clip_of("cmu", "a", chain_skeleton(3), 20));
  const StorageReport r = report_or_die(**archive);
  EXPECT_EQ(r.db_file_bytes, 0);
  EXPECT_EQ(r.sqlite_overhead_bytes, 0);
  EXPECT_EQ(r.sqlite.main_file_bytes, 0);
  EXPECT_GT(r.sqlite.page_count, 0);
  EXPECT_EQ(payload_parts(r), r.stored_bytes);
  EXPECT_EQ(r.model_sharing.models, 0);
  EXPECT_EQ(r.model_sharing.clips_per_model_max, 0);
}

}  // namespace
}  // namespace mocarc::store
