#include "store/archive.h"
#include "store/schema.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdlib>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/blob.h"
#include "core/hash.h"
#include "store/migrations.h"
#include "store/record_bytes.h"
#include "store/sqlite_connection.h"
#include "store/store_fixtures.h"
#include "support/archive_targets.h"
#include "support/test_support.h"

namespace mocarc::store {
namespace {

using motion::ChannelType;
using motion::Joint;
using motion::Skeleton;

using testing::chain_skeleton;
using testing::framed;

NewBlock make_block(std::string stream, std::int64_t first, std::int64_t count,
                    std::size_t size = 40) {
  NewBlock b;
  b.stream = std::move(stream);
  b.first_frame = first;
  b.frame_count = count;
  b.payload = framed(BlobKind::kReferenceBlock, size, static_cast<std::uint8_t>(first));
  return b;
}

NewClip make_clip(const std::string& collection, const std::string& name, const Skeleton& skeleton,
                  std::int64_t frames = 25) {
  NewClip clip;
  ClipRecord& r = clip.record;
  r.collection = collection;
  r.name = name;
  r.source_path = "/data/" + collection + "/" + name + ".bvh";
  r.source_format = "bvh";
  r.source_hash = content_hash_hex(std::string_view(name));
  r.source_bytes = 10000 + static_cast<std::int64_t>(name.size());
  r.frames = frames;
  r.frame_time_s = 1.0 / 120.0;
  r.channels = skeleton.channel_count();
  r.raw_f32_bytes = 4 * r.channels * frames;
  r.units = "cm";
  r.codec = "reference";
  r.error_target_kind = "tolerance";
  r.error_target = 0.01;
  r.max_err = 0.009;
  r.shell_distance = 3.0;
  r.metric_max_err = 0.0095;
  r.mean_err = 0.004;
  r.distortion = 1.5;
  clip.skeleton = skeleton;
  clip.header = framed(BlobKind::kReferenceHeader, 24, 3);
  clip.blocks = {make_block("a", 0, 10), make_block("a", 10, 10), make_block("a", 20, 5),
                 make_block("b", 0, 25, 64)};
  return clip;
}

std::unique_ptr<Archive> open_or_die(const std::string& path) {
  auto archive = Archive::open(path);
  EXPECT_TRUE(archive.ok()) << archive.error().message;
  if (!archive) return nullptr;
  return std::move(*archive);
}

std::int64_t insert_or_die(Archive& archive, const NewClip& clip, bool replace = false) {
  auto id = archive.insert_clip(clip, replace);
  EXPECT_TRUE(id.ok()) << id.error().message;
  return id ? *id : -1;
}

// A second, raw connection, as another program (or an attacker) would have.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK);
    sqlite3_busy_timeout(db_, 5000);
    EXPECT_TRUE(register_record_bytes(db_).ok());
  }
  ~RawDb() { sqlite3_close(db_); }
  void exec(const std::string& sql) {
    char* message = nullptr;
    EXPECT_EQ(sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message), SQLITE_OK)
        << sql << ": " << (message ? message : "");
    sqlite3_free(message);
  }
  std::int64_t integer(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
    const std::int64_t v = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return v;
  }
  std::string text(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
    const char* t = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    std::string v = t ? t : "";
    sqlite3_finalize(stmt);
    return v;
  }
  Bytes blob(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
    const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt, 0));
    Bytes v(data, data + sqlite3_column_bytes(stmt, 0));
    sqlite3_finalize(stmt);
    return v;
  }
  void set_blob(const std::string& sql, const Bytes& value) {
    sqlite3_stmt* stmt = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    sqlite3_bind_blob(stmt, 1, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_DONE) << sql;
    sqlite3_finalize(stmt);
  }

 private:
  sqlite3* db_ = nullptr;
};

int newest_version() { return migrations(Backend::kSqlite).back().version; }

// ---- Opening and migrations ----

TEST(ArchiveOpen, MemoryArchiveIsMigratedToTheNewestSchema) {
  auto archive = open_or_die(":memory:");
  ASSERT_TRUE(archive);
  EXPECT_EQ(archive->schema_version(), newest_version());
  auto clips = archive->list_clips(std::nullopt);
  ASSERT_TRUE(clips.ok()) << clips.error().message;
  EXPECT_TRUE(clips->empty());
}

TEST(ArchiveOpen, MigrationsAreNumberedUpwardsFromOneAndBothBackendsHaveTheSame) {
  const auto& sqlite = migrations(Backend::kSqlite);
  const auto& postgres = migrations(Backend::kPostgres);
  ASSERT_FALSE(sqlite.empty());
  ASSERT_EQ(sqlite.size(), postgres.size());
  EXPECT_EQ(sqlite[0].version, 1);
  for (std::size_t i = 0; i < sqlite.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(sqlite[i].version, sqlite[i - 1].version) << sqlite[i].file;
    }
    EXPECT_EQ(sqlite[i].version, postgres[i].version) << postgres[i].file;
    EXPECT_FALSE(sqlite[i].sql.empty());
    EXPECT_FALSE(postgres[i].sql.empty());
  }
}

TEST(ArchiveOpen, AnArchiveWithAMigrationThisBuildDoesNotKnowIsRefused) {
  test::TempDir dir;
  const std::string path = (dir / "future.db").string();
  { ASSERT_TRUE(open_or_die(path)); }
  {
    RawDb raw(path);
    raw.exec("INSERT INTO schema_migrations(version, file) VALUES (999, '999_future.sql')");
  }
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive);
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find("schema migration 999"), std::string::npos)
      << archive.error().message;
  EXPECT_NE(archive.error().message.find("newer mocarc"), std::string::npos)
      << archive.error().message;
}

TEST(ArchiveOpen, NewFileGetsApplicationIdMigrationsAndWal) {
  test::TempDir dir;
  const std::string path = dir / "archive.db";
  { ASSERT_TRUE(open_or_die(path)); }
  RawDb raw(path);
  EXPECT_EQ(raw.integer("PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(raw.integer("SELECT MAX(version) FROM schema_migrations"), newest_version());
  EXPECT_EQ(raw.text("PRAGMA journal_mode"), "wal");
  for (const char* table : {"collections", "skeletons", "clips", "models", "clip_models",
                            "search_features", "ingest_claims"}) {
    EXPECT_EQ(
        raw.integer(std::string("SELECT COUNT(*) FROM sqlite_master WHERE name = '") + table + "'"),
        1)
        << table;
  }
}

// Layout 2 before the format froze had no archive_format table: refused with what to do, and
// so is an archive of another format.
TEST(ArchiveOpen, AnArchiveWithoutAReleasedFormatIsRefusedWithWhatToDo) {
  test::TempDir dir;
  const std::string path = dir / "layout2.db";
  ASSERT_TRUE(Archive::open(path).ok());
  {
    RawDb raw(path);
    EXPECT_EQ(raw.integer("SELECT version FROM archive_format"), kArchiveFormat);
    raw.exec("DROP TABLE archive_format");
  }
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find("written by an unreleased mocarc format"),
            std::string::npos)
      << archive.error().message;
  EXPECT_NE(archive.error().message.find("re-ingest"), std::string::npos)
      << archive.error().message;
  {
    RawDb raw(path);
    EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM sqlite_master WHERE name = 'archive_format'"), 0);
    raw.exec(
        "CREATE TABLE archive_format (version INTEGER PRIMARY KEY);"
        " INSERT INTO archive_format VALUES (2)");
  }
  archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_NE(archive.error().message.find("archive format 2, this build of mocarc reads format 1;"
                                         " use a newer mocarc"),
            std::string::npos)
      << archive.error().message;
}

// Layout 1 (one row per block, hex hashes) was never released: its archives are refused with
// what to do, not misread.
TEST(ArchiveOpen, AnArchiveOfTheUnreleasedLayoutIsRefusedWithWhatToDo) {
  test::TempDir dir;
  const std::string path = dir / "old.db";
  {
    RawDb raw(path);
    raw.exec("PRAGMA application_id = " + std::to_string(kUnreleasedApplicationId) +
             "; PRAGMA user_version = 7; CREATE TABLE blocks(id INTEGER PRIMARY KEY)");
  }
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find(path), std::string::npos) << archive.error().message;
  EXPECT_NE(archive.error().message.find("written by an unreleased mocarc format"),
            std::string::npos)
      << archive.error().message;
  EXPECT_NE(archive.error().message.find("re-ingest"), std::string::npos)
      << archive.error().message;
  // Left as it was.
  RawDb raw(path);
  EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM sqlite_master"), 1);
}

TEST(ArchiveOpen, NewFileGetsTheChosenPageSizeAndAnExistingFileKeepsItsOwn) {
  test::TempDir dir;
  const std::string fresh = dir / "fresh.db";
  { ASSERT_TRUE(open_or_die(fresh)); }
  EXPECT_EQ(RawDb(fresh).integer("PRAGMA page_size"), kNewArchivePageSize);
  // A file that already has pages (here an empty archive of 4 kB pages that no migration has
  // touched yet) keeps its page size: the pragma only applies before the first page is written.
  const std::string existing = dir / "existing.db";
  {
    RawDb raw(existing);
    raw.exec("PRAGMA page_size = 4096; PRAGMA application_id = " + std::to_string(kApplicationId));
  }
  {
    auto archive = open_or_die(existing);
    ASSERT_TRUE(archive);
    insert_or_die(*archive, make_clip("cmu", "07_01", chain_skeleton(4)));
  }
  RawDb raw(existing);
  EXPECT_EQ(raw.integer("PRAGMA page_size"), 4096);
  EXPECT_EQ(raw.integer("SELECT MAX(version) FROM schema_migrations"), newest_version());
}

TEST(ArchiveOpen, ReopenIsIdempotentAndKeepsData) {
  test::TempDir dir;
  const std::string path = dir / "archive.db";
  std::int64_t id = 0;
  {
    auto archive = open_or_die(path);
    ASSERT_TRUE(archive);
    id = insert_or_die(*archive, make_clip("cmu", "07_01", chain_skeleton(4)));
  }
  std::int64_t objects = 0;
  {
    RawDb raw(path);
    objects = raw.integer("SELECT COUNT(*) FROM sqlite_master");
  }
  for (int round = 0; round < 2; ++round) {
    auto archive = open_or_die(path);
    ASSERT_TRUE(archive);
    EXPECT_EQ(archive->schema_version(), newest_version());
    auto found = archive->find_clip("cmu", "07_01");
    ASSERT_TRUE(found.ok()) << found.error().message;
    ASSERT_TRUE(found->has_value());
    EXPECT_EQ((*found)->id, id);
  }
  RawDb raw(path);
  EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM sqlite_master"), objects);
  EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM schema_migrations"),
            static_cast<std::int64_t>(migrations(Backend::kSqlite).size()));
}

TEST(ArchiveOpen, EmptyExistingFileBecomesAnArchive) {
  test::TempDir dir;
  const std::string path = dir / "empty.db";
  test::write_text(path, "");
  auto archive = open_or_die(path);
  ASSERT_TRUE(archive);
  EXPECT_EQ(archive->schema_version(), newest_version());
}

TEST(ArchiveOpen, RefusesAnSqliteFileOfAnotherApplication) {
  test::TempDir dir;
  const std::string path = dir / "other.db";
  {
    RawDb raw(path);
    raw.exec("PRAGMA application_id = 1234; CREATE TABLE t(x)");
  }
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find(path), std::string::npos) << archive.error().message;
  EXPECT_NE(archive.error().message.find("not a mocarc archive"), std::string::npos);
  EXPECT_NE(archive.error().message.find("application_id is 0x000004d2"), std::string::npos)
      << archive.error().message;
}

TEST(ArchiveOpen, RefusesAnSqliteFileWithoutApplicationIdThatHoldsTables) {
  test::TempDir dir;
  const std::string path = dir / "other.db";
  {
    RawDb raw(path);
    raw.exec("CREATE TABLE notes(x)");
  }
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find(path), std::string::npos) << archive.error().message;
  // Nothing was added to the other program's database.
  RawDb raw(path);
  EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM sqlite_master"), 1);
  EXPECT_EQ(raw.integer("PRAGMA application_id"), 0);
}

TEST(ArchiveOpen, RefusesAFileThatIsNotSqlite) {
  test::TempDir dir;
  const std::string path = dir / "walk.bvh";
  test::write_text(path, std::string("HIERARCHY\nROOT Hips\n{\n") + std::string(2000, 'x'));
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(archive.error().message.find(path), std::string::npos) << archive.error().message;
  EXPECT_NE(archive.error().message.find("not an SQLite database"), std::string::npos)
      << archive.error().message;
  // The file is left as it was.
  EXPECT_EQ(test::read_text(path).substr(0, 9), "HIERARCHY");
}

TEST(ArchiveOpen, SqliteFailuresNameTheFileAndTheOperation) {
  test::TempDir dir;
  const std::string path = dir / "no-such-dir" / "archive.db";
  auto archive = Archive::open(path);
  ASSERT_FALSE(archive.ok());
  EXPECT_EQ(archive.error().code, ErrorCode::kIo);
  EXPECT_EQ(archive.error().message.rfind(path + ": sqlite: ", 0), 0u) << archive.error().message;
  EXPECT_NE(archive.error().message.find("(while opening the archive)"), std::string::npos)
      << archive.error().message;
}

// ---- Clips: insert, find, list, resolve, load ----

class ArchiveClips : public ::testing::TestWithParam<test::ArchiveBackend> {
 protected:
  void SetUp() override {
    path_ = test::fresh_archive_target(GetParam(), dir_);
    archive_ = open_or_die(path_);
    ASSERT_TRUE(archive_);
  }
  test::TempDir dir_;
  std::string path_;
  std::unique_ptr<Archive> archive_;
};

INSTANTIATE_TEST_SUITE_P(Backends, ArchiveClips, ::testing::ValuesIn(test::archive_backends()),
                         [](const auto& info) { return test::backend_name(info.param); });

TEST_P(ArchiveClips, InsertThenFindReturnsTheRecord) {
  const NewClip clip = make_clip("cmu", "subject/07_01", chain_skeleton(5));
  const std::int64_t id = insert_or_die(*archive_, clip);
  ASSERT_GT(id, 0);

  auto found = archive_->find_clip("cmu", "subject/07_01");
  ASSERT_TRUE(found.ok()) << found.error().message;
  ASSERT_TRUE(found->has_value());
  const ClipRecord& r = **found;
  EXPECT_EQ(r.id, id);
  EXPECT_EQ(r.collection, "cmu");
  EXPECT_EQ(r.name, "subject/07_01");
  EXPECT_EQ(r.joints, 5);
  EXPECT_EQ(r.source_path, clip.record.source_path);
  EXPECT_EQ(r.source_format, "bvh");
  EXPECT_EQ(r.source_hash, clip.record.source_hash);
  EXPECT_EQ(r.source_bytes, clip.record.source_bytes);
  EXPECT_EQ(r.frames, 25);
  EXPECT_DOUBLE_EQ(r.frame_time_s, 1.0 / 120.0);
  EXPECT_EQ(r.channels, clip.record.channels);
  EXPECT_EQ(r.raw_f32_bytes, clip.record.raw_f32_bytes);
  EXPECT_EQ(r.units, "cm");
  EXPECT_EQ(r.codec, "reference");
  EXPECT_EQ(r.error_target_kind, "tolerance");
  EXPECT_DOUBLE_EQ(r.error_target, 0.01);
  EXPECT_DOUBLE_EQ(r.max_err, 0.009);
  EXPECT_DOUBLE_EQ(r.shell_distance, 3.0);
  EXPECT_DOUBLE_EQ(r.metric_max_err, 0.0095);
  EXPECT_DOUBLE_EQ(r.tolerance_cap, 0.0);
  EXPECT_DOUBLE_EQ(r.mean_err, 0.004);
  EXPECT_DOUBLE_EQ(r.distortion, 1.5);
  EXPECT_EQ(r.ingested_at.size(), 20u) << r.ingested_at;
  EXPECT_EQ(r.ingested_at.back(), 'Z');
  // At least the header, the blocks and the whole definition of its only skeleton.
  std::int64_t payload_bytes = static_cast<std::int64_t>(clip.header.size());
  for (const NewBlock& b : clip.blocks)
    payload_bytes += static_cast<std::int64_t>(b.payload.size());
  payload_bytes += static_cast<std::int64_t>(clip.skeleton.serialize().size());
  EXPECT_GT(r.stored_bytes, payload_bytes);
  EXPECT_LT(r.stored_bytes, payload_bytes + 1000);

  auto missing = archive_->find_clip("cmu", "07_02");
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());
  auto other_collection = archive_->find_clip("bandai", "subject/07_01");
  ASSERT_TRUE(other_collection.ok());
  EXPECT_FALSE(other_collection->has_value());
}

TEST_P(ArchiveClips, ListIsOrderedByCollectionThenNameAndFilters) {
  const Skeleton s = chain_skeleton(3);
  insert_or_die(*archive_, make_clip("zeta", "b", s));
  insert_or_die(*archive_, make_clip("alpha", "c", s));
  insert_or_die(*archive_, make_clip("zeta", "a", s));
  insert_or_die(*archive_, make_clip("alpha", "a", s));

  auto all = archive_->list_clips(std::nullopt);
  ASSERT_TRUE(all.ok()) << all.error().message;
  std::vector<std::string> labels;
  for (const ClipRecord& r : *all) labels.push_back(r.collection + "/" + r.name);
  EXPECT_EQ(labels, (std::vector<std::string>{"alpha/a", "alpha/c", "zeta/a", "zeta/b"}));

  auto zeta = archive_->list_clips(std::string("zeta"));
  ASSERT_TRUE(zeta.ok()) << zeta.error().message;
  ASSERT_EQ(zeta->size(), 2u);
  EXPECT_EQ((*zeta)[0].name, "a");
  EXPECT_EQ((*zeta)[1].name, "b");
  // A filtered list reports the same stored bytes as the full one (shares span collections).
  EXPECT_EQ((*zeta)[0].stored_bytes, (*all)[2].stored_bytes);
  EXPECT_EQ((*zeta)[1].stored_bytes, (*all)[3].stored_bytes);

  auto unknown = archive_->list_clips(std::string("nope"));
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
  EXPECT_NE(unknown.error().message.find("nope"), std::string::npos);
}

TEST_P(ArchiveClips, ResolveByIdOrNameAndReportsAmbiguity) {
  const Skeleton s = chain_skeleton(3);
  const std::int64_t a = insert_or_die(*archive_, make_clip("cmu", "walk", s));
  const std::int64_t b = insert_or_die(*archive_, make_clip("xia", "walk", s));
  const std::int64_t run = insert_or_die(*archive_, make_clip("cmu", "run/fast", s));

  auto by_id = archive_->resolve_clip(std::to_string(b));
  ASSERT_TRUE(by_id.ok()) << by_id.error().message;
  EXPECT_EQ(by_id->collection, "xia");

  auto by_name = archive_->resolve_clip("run/fast");
  ASSERT_TRUE(by_name.ok()) << by_name.error().message;
  EXPECT_EQ(by_name->id, run);

  auto ambiguous = archive_->resolve_clip("walk");
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_EQ(ambiguous.error().code, ErrorCode::kUsage);
  const std::string& message = ambiguous.error().message;
  EXPECT_NE(message.find("cmu (id " + std::to_string(a) + ")"), std::string::npos) << message;
  EXPECT_NE(message.find("xia (id " + std::to_string(b) + ")"), std::string::npos) << message;

  auto unknown = archive_->resolve_clip("jump");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
  EXPECT_NE(unknown.error().message.find("jump"), std::string::npos);

  auto unknown_id = archive_->resolve_clip("999999");
  ASSERT_FALSE(unknown_id.ok());
  EXPECT_EQ(unknown_id.error().code, ErrorCode::kNotFound);

  // Digits that are no clip's id still match a clip of that name.
  const std::int64_t numbered = insert_or_die(*archive_, make_clip("bandai", "4711", s));
  auto digits_name = archive_->resolve_clip("4711");
  ASSERT_TRUE(digits_name.ok()) << digits_name.error().message;
  EXPECT_EQ(digits_name->id, numbered);
}

TEST_P(ArchiveClips, LoadReturnsOnlyBlocksOverlappingTheRange) {
  const NewClip clip = make_clip("cmu", "07_01", chain_skeleton(4));
  const std::int64_t id = insert_or_die(*archive_, clip);

  auto spans = [](const ClipPayload& p) {
    std::vector<std::string> out;
    for (const StoredBlock& b : p.blocks) {
      out.push_back(b.stream + std::to_string(b.first_frame) + "+" + std::to_string(b.frame_count));
    }
    return out;
  };

  auto middle = archive_->load_clip(id, 12, 5);  // frames 12..16
  ASSERT_TRUE(middle.ok()) << middle.error().message;
  EXPECT_EQ(spans(*middle), (std::vector<std::string>{"a10+10", "b0+25"}));
  EXPECT_EQ(middle->record.id, id);
  EXPECT_EQ(middle->skeleton, clip.skeleton);
  EXPECT_EQ(middle->header, clip.header);
  EXPECT_EQ(middle->blocks[0].payload, clip.blocks[1].payload);
  EXPECT_EQ(middle->blocks[1].payload, clip.blocks[3].payload);

  // The range ends are exact: [10, 20) touches one "a" block, [9, 21) three.
  auto exact = archive_->load_clip(id, 10, 10);
  ASSERT_TRUE(exact.ok());
  EXPECT_EQ(spans(*exact), (std::vector<std::string>{"a10+10", "b0+25"}));
  auto wider = archive_->load_clip(id, 9, 12);
  ASSERT_TRUE(wider.ok());
  EXPECT_EQ(spans(*wider), (std::vector<std::string>{"a0+10", "a10+10", "a20+5", "b0+25"}));

  // A huge count means "to the end" without overflowing.
  auto tail = archive_->load_clip(id, 20, std::numeric_limits<std::int64_t>::max());
  ASSERT_TRUE(tail.ok()) << tail.error().message;
  EXPECT_EQ(spans(*tail), (std::vector<std::string>{"a20+5", "b0+25"}));

  auto past_end = archive_->load_clip(id, 25, 10);
  ASSERT_TRUE(past_end.ok());
  EXPECT_TRUE(past_end->blocks.empty());
  EXPECT_EQ(past_end->header, clip.header);

  auto empty = archive_->load_clip(id, 12, 0);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->blocks.empty());

  auto negative = archive_->load_clip(id, -1, 5);
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().code, ErrorCode::kUsage);

  auto unknown = archive_->load_clip(id + 100, 0, 5);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
}

TEST_P(ArchiveClips, IdenticalSkeletonsAreStoredOnce) {
  const std::int64_t a = insert_or_die(*archive_, make_clip("cmu", "a", chain_skeleton(4)));
  const std::int64_t b = insert_or_die(*archive_, make_clip("xia", "b", chain_skeleton(4)));
  const std::int64_t c = insert_or_die(*archive_, make_clip("cmu", "c", chain_skeleton(4, 2.0)));
  auto ra = archive_->resolve_clip(std::to_string(a));
  auto rb = archive_->resolve_clip(std::to_string(b));
  auto rc = archive_->resolve_clip(std::to_string(c));
  ASSERT_TRUE(ra.ok() && rb.ok() && rc.ok());
  EXPECT_EQ(ra->skeleton_id, rb->skeleton_id);
  EXPECT_NE(ra->skeleton_id, rc->skeleton_id);
  auto report = archive_->report();
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->skeletons, 2);
  EXPECT_EQ(report->skeleton_bytes,
            static_cast<std::int64_t>(chain_skeleton(4).serialize().size() +
                                      chain_skeleton(4, 2.0).serialize().size()));
}

TEST_P(ArchiveClips, ExistingNameIsAConflictUnlessReplaced) {
  NewClip first = make_clip("cmu", "07_01", chain_skeleton(4));
  const std::int64_t old_id = insert_or_die(*archive_, first);

  NewClip second = make_clip("cmu", "07_01", chain_skeleton(6, 3.0), 40);
  second.blocks = {make_block("z", 0, 40, 100)};
  auto conflict = archive_->insert_clip(second, /*replace=*/false);
  ASSERT_FALSE(conflict.ok());
  EXPECT_EQ(conflict.error().code, ErrorCode::kConflict);
  EXPECT_NE(conflict.error().message.find("cmu/07_01"), std::string::npos)
      << conflict.error().message;
  // The conflict changed nothing.
  auto kept = archive_->load_clip(old_id, 0, 100);
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_EQ(kept->record.frames, 25);
  EXPECT_EQ(kept->blocks.size(), 4u);
  auto before = archive_->report();
  ASSERT_TRUE(before.ok());
  EXPECT_EQ(before->skeletons, 1);

  const std::int64_t new_id = insert_or_die(*archive_, second, /*replace=*/true);
  EXPECT_NE(new_id, old_id);
  auto gone = archive_->load_clip(old_id, 0, 100);
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().code, ErrorCode::kNotFound);
  auto replaced = archive_->load_clip(new_id, 0, 100);
  ASSERT_TRUE(replaced.ok()) << replaced.error().message;
  EXPECT_EQ(replaced->record.frames, 40);
  EXPECT_EQ(replaced->skeleton, second.skeleton);
  ASSERT_EQ(replaced->blocks.size(), 1u);
  EXPECT_EQ(replaced->blocks[0].stream, "z");

  // The old skeleton went with the old clip; the old blocks went by cascade.
  auto after = archive_->report();
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->clips, 1);
  EXPECT_EQ(after->skeletons, 1);
  ASSERT_EQ(after->streams.size(), 1u);
  EXPECT_EQ(after->streams[0].stream, "z");
  EXPECT_EQ(after->streams[0].blocks, 1);
}

TEST_P(ArchiveClips, ReplacingWithTheSameSkeletonKeepsIt) {
  const Skeleton s = chain_skeleton(4);
  insert_or_die(*archive_, make_clip("cmu", "07_01", s));
  const std::int64_t id = insert_or_die(*archive_, make_clip("cmu", "07_01", s), true);
  auto loaded = archive_->load_clip(id, 0, 10);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->skeleton, s);
  auto report = archive_->report();
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->clips, 1);
  EXPECT_EQ(report->skeletons, 1);
}

TEST_P(ArchiveClips, RemoveDeletesTheClipAndWhatOnlyItUsed) {
  const Skeleton shared = chain_skeleton(4);
  const std::int64_t a = insert_or_die(*archive_, make_clip("cmu", "a", shared));
  const std::int64_t b = insert_or_die(*archive_, make_clip("xia", "b", shared));

  ASSERT_TRUE(archive_->remove_clip(a).ok());
  auto report = archive_->report();
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->clips, 1);
  EXPECT_EQ(report->skeletons, 1);  // still used by b
  auto cmu = archive_->list_clips(std::string("cmu"));
  ASSERT_FALSE(cmu.ok());  // the emptied collection went too
  EXPECT_EQ(cmu.error().code, ErrorCode::kNotFound);

  ASSERT_TRUE(archive_->remove_clip(b).ok());
  report = archive_->report();
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->clips, 0);
  EXPECT_EQ(report->skeletons, 0);
  EXPECT_EQ(report->skeleton_bytes, 0);
  EXPECT_TRUE(report->streams.empty());
  EXPECT_TRUE(report->collections.empty());
  EXPECT_EQ(report->stored_bytes, 0);

  auto again = archive_->remove_clip(b);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, ErrorCode::kNotFound);
}

TEST_P(ArchiveClips, ReportTotalsAddUp) {
  // Two clips share one skeleton (its bytes split between them), one has its own.
  const Skeleton shared = chain_skeleton(5);
  insert_or_die(*archive_, make_clip("cmu", "a", shared, 25));
  insert_or_die(*archive_, make_clip("cmu", "b", shared, 25));
  NewClip other = make_clip("bandai", "c", chain_skeleton(7, 2.0), 60);
  other.blocks = {make_block("a", 0, 30, 33), make_block("a", 30, 30, 17),
                  make_block("c", 0, 60, 91)};
  insert_or_die(*archive_, other);

  auto clips = archive_->list_clips(std::nullopt);
  ASSERT_TRUE(clips.ok());
  auto report = archive_->report();
  ASSERT_TRUE(report.ok()) << report.error().message;
  const StorageReport& r = *report;

  std::int64_t clip_stored = 0, frames = 0, raw = 0, source = 0;
  double duration = 0.0;
  for (const ClipRecord& c : *clips) {
    clip_stored += c.stored_bytes;
    frames += c.frames;
    raw += c.raw_f32_bytes;
    source += c.source_bytes;
    duration += static_cast<double>(c.frames) * c.frame_time_s;
  }
  EXPECT_EQ(r.clips, 3);
  EXPECT_EQ(r.stored_bytes, clip_stored);
  EXPECT_EQ(r.frames, frames);
  EXPECT_EQ(r.frames, 110);
  EXPECT_EQ(r.raw_f32_bytes, raw);
  EXPECT_EQ(r.source_bytes, source);
  EXPECT_DOUBLE_EQ(r.duration_s, duration);

  // Stored bytes are exactly skeletons + headers + block payloads + metadata.
  std::int64_t stream_bytes = 0;
  for (const StreamUsage& s : r.streams) stream_bytes += s.bytes;
  EXPECT_EQ(r.stored_bytes, r.skeleton_bytes + r.header_bytes + stream_bytes + r.metadata_bytes);
  EXPECT_GT(r.metadata_bytes, 0);

  // Per stream: the payload sizes inserted.
  const NewClip plain = make_clip("x", "y", shared);
  std::int64_t a_bytes = 2 * static_cast<std::int64_t>(plain.blocks[0].payload.size() +
                                                       plain.blocks[1].payload.size() +
                                                       plain.blocks[2].payload.size());
  a_bytes +=
      static_cast<std::int64_t>(other.blocks[0].payload.size() + other.blocks[1].payload.size());
  ASSERT_EQ(r.streams.size(), 3u);
  EXPECT_EQ(r.streams[0].stream, "a");
  EXPECT_EQ(r.streams[0].blocks, 8);
  EXPECT_EQ(r.streams[0].bytes, a_bytes);
  EXPECT_EQ(r.streams[1].stream, "b");
  EXPECT_EQ(r.streams[1].blocks, 2);
  EXPECT_EQ(r.streams[1].bytes, 2 * static_cast<std::int64_t>(plain.blocks[3].payload.size()));
  EXPECT_EQ(r.streams[2].stream, "c");
  EXPECT_EQ(r.streams[2].bytes, static_cast<std::int64_t>(other.blocks[2].payload.size()));
  // The codec headers, and the store's block index of each clip.
  EXPECT_GT(r.index_bytes, 0);
  EXPECT_EQ(r.header_bytes, 3 * static_cast<std::int64_t>(plain.header.size()) + r.index_bytes);
  EXPECT_EQ(r.skeletons, 2);

  // The shared skeleton is split between its two clips (to the byte, whatever the remainder).
  const std::int64_t shared_bytes = static_cast<std::int64_t>(shared.serialize().size());
  const ClipRecord& ca = (*clips)[1];
  const ClipRecord& cb = (*clips)[2];
  ASSERT_EQ(ca.name, "a");
  ASSERT_EQ(cb.name, "b");
  // Less their metadata (whose size depends on the ids their rows hold), a and b differ by at
  // most the rounding of the share; the shares sum to the definition.
  auto payloads = [&](const ClipRecord& c) {
    ReportOptions options;
    options.clip_id = c.id;
    auto detail = archive_->report(options);
    EXPECT_TRUE(detail.ok() && detail->clip);
    return detail.ok() && detail->clip ? c.stored_bytes - detail->clip->metadata_bytes : 0;
  };
  EXPECT_LE(std::abs(payloads(ca) - payloads(cb)), 1);
  const std::int64_t own_bytes = payloads(ca) + payloads(cb) - shared_bytes;
  EXPECT_EQ(own_bytes % 2, 0);

  // Per collection, ordered by name.
  ASSERT_EQ(r.collections.size(), 2u);
  EXPECT_EQ(r.collections[0].collection, "bandai");
  EXPECT_EQ(r.collections[0].clips, 1);
  EXPECT_EQ(r.collections[0].frames, 60);
  EXPECT_EQ(r.collections[1].collection, "cmu");
  EXPECT_EQ(r.collections[1].clips, 2);
  EXPECT_EQ(r.collections[1].stored_bytes, ca.stored_bytes + cb.stored_bytes);
  EXPECT_EQ(r.collections[0].stored_bytes + r.collections[1].stored_bytes, r.stored_bytes);

  if (GetParam() != test::ArchiveBackend::kMemory) {
    EXPECT_GT(r.db_file_bytes, 0);
  } else {
    EXPECT_EQ(r.db_file_bytes, 0);
  }
}

TEST_P(ArchiveClips, VerifyOfAHealthyArchiveFindsNothing) {
  insert_or_die(*archive_, make_clip("cmu", "a", chain_skeleton(4)));
  insert_or_die(*archive_, make_clip("cmu", "b", chain_skeleton(4)));
  auto problems = archive_->verify_storage();
  ASSERT_TRUE(problems.ok()) << problems.error().message;
  for (const VerifyProblem& p : *problems) ADD_FAILURE() << p.where << ": " << p.what;
}

TEST_P(ArchiveClips, InvalidBlobsAreRefused) {
  NewClip bad_header = make_clip("cmu", "a", chain_skeleton(4));
  bad_header.header = {1, 2, 3};
  auto header = archive_->insert_clip(bad_header, false);
  ASSERT_FALSE(header.ok());
  EXPECT_EQ(header.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(header.error().message.find("cmu/a: header"), std::string::npos)
      << header.error().message;

  NewClip bad_block = make_clip("cmu", "a", chain_skeleton(4));
  bad_block.blocks[2].payload[kBlobHeaderBytes + 1] ^= 0x10;  // breaks the framing checksum
  auto block = archive_->insert_clip(bad_block, false);
  ASSERT_FALSE(block.ok());
  EXPECT_EQ(block.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(block.error().message.find("block 2"), std::string::npos) << block.error().message;
  EXPECT_NE(block.error().message.find("checksum"), std::string::npos) << block.error().message;
}

TEST_P(ArchiveClips, InsertFailingMidwayLeavesNothingBehind) {
  // A clip already there must survive a failed insert and a failed replace untouched.
  const std::int64_t kept = insert_or_die(*archive_, make_clip("cmu", "kept", chain_skeleton(3)));
  auto before = archive_->report();
  ASSERT_TRUE(before.ok());

  // New collection, new skeleton, two good blocks stored, then a bad one.
  NewClip failing = make_clip("fresh", "x", chain_skeleton(9, 4.0));
  failing.blocks.push_back(make_block("a", 25, 5));
  failing.blocks.back().payload.resize(10);  // truncated framing
  ASSERT_FALSE(archive_->insert_clip(failing, false).ok());

  // The same failure while replacing "kept": the old clip stays.
  NewClip failing_replace = make_clip("cmu", "kept", chain_skeleton(9, 4.0));
  failing_replace.blocks = failing.blocks;
  ASSERT_FALSE(archive_->insert_clip(failing_replace, true).ok());

  auto after = archive_->report();
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->clips, before->clips);
  EXPECT_EQ(after->skeletons, before->skeletons);
  EXPECT_EQ(after->skeleton_bytes, before->skeleton_bytes);
  EXPECT_EQ(after->stored_bytes, before->stored_bytes);
  ASSERT_EQ(after->streams.size(), before->streams.size());
  for (std::size_t i = 0; i < after->streams.size(); ++i) {
    EXPECT_EQ(after->streams[i].blocks, before->streams[i].blocks);
  }
  auto fresh = archive_->list_clips(std::string("fresh"));
  ASSERT_FALSE(fresh.ok());
  EXPECT_EQ(fresh.error().code, ErrorCode::kNotFound);
  auto still = archive_->load_clip(kept, 0, 100);
  ASSERT_TRUE(still.ok()) << still.error().message;
  EXPECT_EQ(still->skeleton, chain_skeleton(3));
  EXPECT_EQ(still->blocks.size(), 4u);
  // The archive still takes writes: no transaction was left open.
  insert_or_die(*archive_, make_clip("fresh", "y", chain_skeleton(3)));

  if (GetParam() == test::ArchiveBackend::kFile) {
    archive_.reset();
    RawDb raw(path_);
    EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM collections"), 2);
    EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM skeletons"), 1);
    EXPECT_EQ(raw.integer("SELECT COUNT(*) FROM clips"), 2);
  }
}

// ---- Corruption and concurrency on a file, through a second connection ----

class ArchiveFile : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_ / "archive.db";
    archive_ = open_or_die(path_);
    ASSERT_TRUE(archive_);
    id_ = insert_or_die(*archive_, make_clip("cmu", "07_01", chain_skeleton(4)));
    insert_or_die(*archive_, make_clip("cmu", "07_02", chain_skeleton(4)));
  }
  // Problems whose place mentions `where`.
  std::vector<VerifyProblem> problems_at(const std::string& where) {
    auto problems = archive_->verify_storage();
    EXPECT_TRUE(problems.ok()) << problems.error().message;
    std::vector<VerifyProblem> matching;
    if (!problems) return matching;
    for (const VerifyProblem& p : *problems) {
      if (p.where.find(where) != std::string::npos) {
        matching.push_back(p);
      } else {
        ADD_FAILURE() << "unexpected problem: " << p.where << ": " << p.what;
      }
    }
    return matching;
  }
  test::TempDir dir_;
  std::string path_;
  std::unique_ptr<Archive> archive_;
  std::int64_t id_ = 0;
};

TEST_F(ArchiveFile, VerifyFindsClipRanksThatNoLongerAddUp) {
  {
    RawDb raw(path_);
    // A lost decrement, and two clips whose ranks skip one (their shares would not add up).
    raw.exec("UPDATE skeletons SET clip_count = clip_count + 1");
  }
  auto counted = problems_at("skeleton 1");
  ASSERT_EQ(counted.size(), 1u);
  EXPECT_NE(counted[0].what.find("clip_count says 3, 2 clips use it"), std::string::npos)
      << counted[0].what;
  {
    RawDb raw(path_);
    raw.exec("UPDATE skeletons SET clip_count = clip_count - 1");
    raw.exec("UPDATE clips SET skeleton_rank = 2 WHERE skeleton_rank = 1");
  }
  auto ranked = problems_at("skeleton 1");
  ASSERT_EQ(ranked.size(), 1u);
  EXPECT_NE(ranked[0].what.find("ranks run from 0 to 2, not 0 to 1"), std::string::npos)
      << ranked[0].what;
}

// The clip's body holds its header, then its blocks by stream: block 3 (stream 'b') is last.
TEST_F(ArchiveFile, VerifyFindsAFlippedByteInABlockPayload) {
  {
    RawDb raw(path_);
    Bytes body = raw.blob("SELECT body FROM clips WHERE id = " + std::to_string(id_));
    body[body.size() - 5] ^= 0x01;
    raw.set_blob("UPDATE clips SET body = ?1 WHERE id = " + std::to_string(id_), body);
  }
  const std::string where = "clip " + std::to_string(id_) + " (cmu/07_01) block 3";
  const auto problems = problems_at(where);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].what.find("stream 'b'"), std::string::npos) << problems[0].what;
  EXPECT_NE(problems[0].what.find("checksum mismatch"), std::string::npos) << problems[0].what;

  // Loading the clip refuses the damaged block.
  auto loaded = archive_->load_clip(id_, 0, 25);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.error().code, ErrorCode::kCorrupt);
  // Another clip still loads.
  auto other = archive_->load_clip(id_ + 1, 0, 25);
  EXPECT_TRUE(other.ok());
}

TEST_F(ArchiveFile, VerifyFindsADamagedBlockIndex) {
  {
    RawDb raw(path_);
    Bytes index = raw.blob("SELECT block_index FROM clips WHERE id = " + std::to_string(id_));
    index[2] ^= 0x04;
    raw.set_blob("UPDATE clips SET block_index = ?1 WHERE id = " + std::to_string(id_), index);
  }
  const auto problems = problems_at("clip " + std::to_string(id_) + " (cmu/07_01)");
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].what.find("block index: checksum mismatch"), std::string::npos)
      << problems[0].what;
  auto loaded = archive_->load_blocks(id_, 0, 25);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(loaded.error().message.find("cmu/07_01"), std::string::npos) << loaded.error().message;
}

TEST_F(ArchiveFile, VerifyFindsABodyThatIsNotTheSizeItsIndexSays) {
  {
    RawDb raw(path_);
    Bytes body = raw.blob("SELECT body FROM clips WHERE id = " + std::to_string(id_));
    body.push_back(0);
    raw.set_blob("UPDATE clips SET body = ?1 WHERE id = " + std::to_string(id_), body);
  }
  const auto problems = problems_at("clip " + std::to_string(id_) + " (cmu/07_01)");
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].what.find("the body has"), std::string::npos) << problems[0].what;
}

TEST_F(ArchiveFile, VerifyFindsADamagedHeaderAndSkeleton) {
  {
    RawDb raw(path_);
    Bytes body = raw.blob("SELECT body FROM clips WHERE id = " + std::to_string(id_));
    body[0] = 'X';  // the header's magic
    raw.set_blob("UPDATE clips SET body = ?1 WHERE id = " + std::to_string(id_), body);
    Bytes definition = raw.blob("SELECT definition FROM skeletons");
    definition[0] = 'X';  // bad magic
    raw.set_blob("UPDATE skeletons SET definition = ?1", definition);
  }
  auto problems = archive_->verify_storage();
  ASSERT_TRUE(problems.ok()) << problems.error().message;
  bool header = false, skeleton_magic = false, skeleton_hash = false;
  for (const VerifyProblem& p : *problems) {
    if (p.where == "clip " + std::to_string(id_) + " (cmu/07_01) header") header = true;
    if (p.where.rfind("skeleton ", 0) == 0 && p.what.find("magic") != std::string::npos) {
      skeleton_magic = true;
    }
    if (p.where.rfind("skeleton ", 0) == 0 && p.what.find("content hash") != std::string::npos) {
      skeleton_hash = true;
    }
  }
  EXPECT_TRUE(header);
  EXPECT_TRUE(skeleton_magic);
  EXPECT_TRUE(skeleton_hash);
  auto loaded = archive_->load_clip(id_, 0, 1);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.error().code, ErrorCode::kCorrupt);
}

TEST_F(ArchiveFile, ReadersRunWhileAnotherConnectionWrites) {
  RawDb writer(path_);
  writer.exec("BEGIN IMMEDIATE");
  writer.exec("DELETE FROM clip_models; DELETE FROM search_features; DELETE FROM clips");
  // WAL: the archive reads the last committed state while the write is pending.
  auto during = archive_->load_clip(id_, 0, 25);
  ASSERT_TRUE(during.ok()) << during.error().message;
  EXPECT_EQ(during->blocks.size(), 4u);
  auto report = archive_->report();
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->streams.size(), 2u);
  writer.exec("ROLLBACK");

  // And a second Archive on the same file sees the first one's commits.
  auto second = open_or_die(path_);
  ASSERT_TRUE(second);
  insert_or_die(*archive_, make_clip("cmu", "07_03", chain_skeleton(4)));
  auto seen = second->find_clip("cmu", "07_03");
  ASSERT_TRUE(seen.ok());
  EXPECT_TRUE(seen->has_value());
}

}  // namespace
}  // namespace mocarc::store

namespace mocarc::store {
namespace {

// A clip whose two segments use the given models (payloads made from `seeds`).
NewClip clip_with_models(const std::string& name, const Skeleton& skeleton,
                         const std::vector<std::uint8_t>& seeds) {
  NewClip clip = make_clip("cmu", name, skeleton);
  for (std::uint8_t seed : seeds) {
    NewModel m;
    m.payload = framed(BlobKind::kPoseModel, 300, seed);
    m.content_hash = content_hash_hex(m.payload);
    m.topology_hash = content_hash_hex(std::string_view("topology"));
    m.components = 3;
    clip.models.push_back(std::move(m));
  }
  clip.segments = {{0, 20, 0, "coefficients k=3"},
                   {20, 5, static_cast<int>(seeds.size()) - 1, "coefficients k=0 +residuals"}};
  return clip;
}

TEST_P(ArchiveClips, ModelRecordNamesEveryClipThatUsesIt) {
  const Skeleton s = chain_skeleton(5);
  const std::int64_t a = insert_or_die(*archive_, clip_with_models("a", s, {1, 2}));
  const std::int64_t b = insert_or_die(*archive_, clip_with_models("b", s, {2}));
  auto a_segments = archive_->clip_segments(a);
  ASSERT_TRUE(a_segments.ok()) << a_segments.error().message;
  ASSERT_EQ(a_segments->size(), 2u);
  // Model 1 (seed 1) serves a's first segment; model 2 (seed 2) a's second and both of b's.
  const std::int64_t only_a = *(*a_segments)[0].model_id;
  const std::int64_t shared = *(*a_segments)[1].model_id;
  auto one = archive_->model_record(only_a);
  ASSERT_TRUE(one.ok()) << one.error().message;
  EXPECT_EQ(one->segments, 1);
  EXPECT_EQ(one->components, 3);
  EXPECT_EQ(one->bytes, static_cast<std::int64_t>(framed(BlobKind::kPoseModel, 300, 1).size()));
  ASSERT_EQ(one->clips.size(), 1u);
  EXPECT_EQ(one->clips[0].clip_id, a);
  auto both = archive_->model_record(shared);
  ASSERT_TRUE(both.ok()) << both.error().message;
  EXPECT_EQ(both->segments, 3);
  ASSERT_EQ(both->clips.size(), 2u);
  EXPECT_EQ(both->clips[0].name, "a");
  EXPECT_EQ(both->clips[0].segments, 1);
  EXPECT_EQ(both->clips[1].clip_id, b);
  EXPECT_EQ(both->clips[1].collection, "cmu");
  EXPECT_EQ(both->clips[1].segments, 2);
  auto missing = archive_->model_record(shared + 100);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

// Shares of a shared row come from ranks kept as clips come and go (a removed clip's rank goes
// to the last-ranked one): after removals from the middle, a replace and new clips, every
// clip's share is still exact, however it is read.
TEST_P(ArchiveClips, SharesStayExactAsClipsComeAndGo) {
  const Skeleton s = chain_skeleton(5);
  std::vector<std::int64_t> ids;
  for (const char* name : {"a", "b", "c", "d", "e", "f"}) {
    ids.push_back(insert_or_die(*archive_, clip_with_models(name, s, {1, 2})));
  }
  ASSERT_TRUE(archive_->remove_clip(ids[1]).ok());
  ASSERT_TRUE(archive_->remove_clip(ids[3]).ok());
  insert_or_die(*archive_, clip_with_models("e", s, {2, 3}), true);
  insert_or_die(*archive_, clip_with_models("g", s, {1}));

  auto problems = archive_->verify_storage();
  ASSERT_TRUE(problems.ok()) << problems.error().message;
  for (const VerifyProblem& p : *problems) ADD_FAILURE() << p.where << ": " << p.what;
  auto listed = archive_->list_clips(std::nullopt);
  ASSERT_TRUE(listed.ok()) << listed.error().message;
  ASSERT_EQ(listed->size(), 5u);
  auto report = archive_->report();
  ASSERT_TRUE(report.ok()) << report.error().message;
  std::int64_t stored = 0;
  for (const ClipRecord& r : *listed) {
    stored += r.stored_bytes;
    auto one = archive_->resolve_clip(std::to_string(r.id));
    ASSERT_TRUE(one.ok()) << one.error().message;
    EXPECT_EQ(one->stored_bytes, r.stored_bytes) << r.name;
  }
  EXPECT_EQ(stored, report->stored_bytes);
  ClipQuery page;
  page.offset = 1;
  page.limit = 2;
  auto paged = archive_->query_clips(page);
  ASSERT_TRUE(paged.ok()) << paged.error().message;
  EXPECT_EQ(paged->total, 5);
  ASSERT_EQ(paged->clips.size(), 2u);
  EXPECT_EQ(paged->clips[0].name, (*listed)[1].name);
  EXPECT_EQ(paged->clips[1].stored_bytes, (*listed)[2].stored_bytes);
}

TEST_P(ArchiveClips, SharedModelsAreStoredOnceAndRemovedWithTheirLastClip) {
  const Skeleton s = chain_skeleton(5);
  const std::int64_t a = insert_or_die(*archive_, clip_with_models("a", s, {1, 2}));
  const std::int64_t b = insert_or_die(*archive_, clip_with_models("b", s, {2}));
  auto models = archive_->list_models(10);
  ASSERT_TRUE(models.ok()) << models.error().message;
  ASSERT_EQ(models->size(), 2u);
  // Most used first: seed 2 serves both clips.
  EXPECT_EQ(models->front().payload, framed(BlobKind::kPoseModel, 300, 2));
  EXPECT_EQ(models->front().topology_hash, content_hash_hex(std::string_view("topology")));

  auto loaded = archive_->load_clip(b, 0, 25);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->models.size(), 1u);
  EXPECT_EQ(loaded->models[0].content_hash, models->front().content_hash);
  // Each clip's stored bytes carry an exact share of the models it uses: against the same clips
  // without models, the difference is every model's bytes once.
  auto without = open_or_die(":memory:");
  auto bare = [&](NewClip c) {
    c.models.clear();
    for (auto& g : c.segments) g.model = -1;
    return c;
  };
  const std::int64_t a0 = insert_or_die(*without, bare(clip_with_models("a", s, {1, 2})));
  const std::int64_t b0 = insert_or_die(*without, bare(clip_with_models("b", s, {2})));
  // A clip's stored bytes less its metadata (whose size depends on the values its rows hold)
  // and its block index (which names its models).
  auto stored = [](Archive& archive, std::int64_t id) {
    ReportOptions options;
    options.clip_id = id;
    auto r = archive.report(options);
    EXPECT_TRUE(r.ok() && r->clip);
    return r.ok() && r->clip
               ? r->clip->record.stored_bytes - r->clip->metadata_bytes - r->clip->index_bytes
               : 0;
  };
  std::int64_t model_bytes = 0;
  for (const auto& m : *models) model_bytes += static_cast<std::int64_t>(m.payload.size());
  EXPECT_EQ(
      stored(*archive_, a) + stored(*archive_, b) - stored(*without, a0) - stored(*without, b0),
      model_bytes);

  ASSERT_TRUE(archive_->remove_clip(a).ok());
  models = archive_->list_models(10);
  ASSERT_TRUE(models.ok());
  ASSERT_EQ(models->size(), 1u);  // seed 1 was a's alone
  ASSERT_TRUE(archive_->remove_clip(b).ok());
  models = archive_->list_models(10);
  ASSERT_TRUE(models.ok());
  EXPECT_TRUE(models->empty());
}

TEST_P(ArchiveClips, ModelsAndSegmentsAreChecked) {
  const Skeleton s = chain_skeleton(5);
  NewClip wrong_hash = clip_with_models("a", s, {1});
  wrong_hash.models[0].content_hash = std::string(32, '0');
  auto r = archive_->insert_clip(wrong_hash, false);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("does not match"), std::string::npos) << r.error().message;
  NewClip gap = clip_with_models("b", s, {1});
  gap.segments[1].first_frame = 21;
  r = archive_->insert_clip(gap, false);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("segment"), std::string::npos) << r.error().message;
  NewClip short_cover = clip_with_models("c", s, {1});
  short_cover.segments.pop_back();
  r = archive_->insert_clip(short_cover, false);
  ASSERT_FALSE(r.ok());
  // Nothing of the refused clips stayed.
  auto models = archive_->list_models(10);
  ASSERT_TRUE(models.ok());
  EXPECT_TRUE(models->empty());
}

}  // namespace
}  // namespace mocarc::store
