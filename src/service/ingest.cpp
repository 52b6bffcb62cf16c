#include "service/ingest.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>
#include <unordered_map>

#include "codec/codec.h"
#include "core/hash.h"
#include "io/asf_amc_reader.h"
#include "io/bvh_reader.h"
#include "io/file_text.h"
#include "service/clip_codec.h"
#include "service/model_library.h"
#include "service/search.h"
#include "service/source_scan.h"
#include "service/unit_detection.h"

namespace mocarc::service {

Status IngestOptions::validate() const {
  if (collection.empty()) return make_error(ErrorCode::kUsage, "collection name is empty");
  if (!units.empty() && !centimetres_per_unit(units)) {
    return make_error(ErrorCode::kUsage,
                      "unknown units '" + units + "' (use cm, mm, m, in or cmu)");
  }
  if (!codec::make_codec(codec))
    return make_error(ErrorCode::kUsage, "unknown codec '" + codec + "'");
  if (jobs < 0 || jobs > 256)
    return make_error(ErrorCode::kUsage,
                      "--jobs must be between 1 and 256 (0: the machine's cores)");
  // A length with a unit needs the files' units. Without --units each file's are detected, and
  // a file whose units are found neither way fails then; here the target's own checks, in cm.
  if (auto t = target.resolve(units.empty() ? "cm" : units); !t) return t.error();
  return Status::success();
}

namespace {

std::string implausible_size_warning(const std::string& path, const UnitGuess& guess) {
  char text[200];
  if (guess.nearest.empty()) {
    std::snprintf(text, sizeof text, "the skeleton has no size (%g)", guess.size);
  } else {
    std::snprintf(text, sizeof text,
                  "the skeleton measures %.3g, a human's size in no unit (as %s: %.0f cm)",
                  guess.size, guess.nearest.c_str(), guess.size_cm);
  }
  return path + ": " + text + "; its lengths stay in source units (give --units to declare them)";
}

// What a worker hands the writer for one source.
struct Prepared {
  IngestFileResult result;
  std::optional<store::NewClip> clip;
  bool claimed = false;  // this worker holds the clip's claim
};

// A claim or a clip's transaction that failed because the connection to the database server
// was lost (a restart of a PostgreSQL server) is run again once connected, at most kAttempts
// times in all; each reconnect waits for up to kReconnectWait while the server comes back.
constexpr int kAttempts = 3;
constexpr auto kReconnectWait = std::chrono::seconds(30);

// The retries of one ingest, shared by the writer and the workers' claims.
class Retries {
 public:
  // Runs `attempt(n)` (n from 1) until it succeeds, fails for another reason than a lost
  // connection (a constraint, a conflict: never retried), or has run kAttempts times;
  // reconnects `archive` before each retry and notes why in `notes`, as for `path`.
  template <typename T, typename Attempt>
  Result<T> run(store::Archive& archive, const std::string& path, std::vector<std::string>& notes,
                const Attempt& attempt) {
    for (int n = 1;; ++n) {
      Result<T> result = attempt(n);
      if (result) {
        server_gone_ = false;
        return result;
      }
      if (result.error().code != ErrorCode::kConnectionLost || n == kAttempts || server_gone_)
        return result;
      if (Status st = archive.reconnect(kReconnectWait); !st) {
        // Not waited for again until something succeeds: with the server gone for good, the
        // remaining clips fail at once rather than after kReconnectWait each.
        server_gone_ = true;
        return make_error(ErrorCode::kConnectionLost,
                          result.error().message + "; " + st.error().message);
      }
      notes.push_back(path + ": " + result.error().message + "; reconnected, retrying (attempt " +
                      std::to_string(n + 1) + " of " + std::to_string(kAttempts) + ")");
    }
  }

 private:
  std::atomic<bool> server_gone_{false};
};

// Stores a prepared clip, retried after a lost connection (Retries).
Result<std::int64_t> insert_retried(store::Archive& archive, const store::NewClip& clip,
                                    bool replace, Retries& retries, IngestFileResult& result) {
  return retries.run<std::int64_t>(
      archive, result.path, result.notes, [&](int attempt) -> Result<std::int64_t> {
        if (attempt > 1) {
          // A connection lost during COMMIT leaves unknown whether the server committed: if it
          // did, the clip is there, whole, from this source. Not inserted twice.
          auto found = archive.find_clip(clip.record.collection, clip.record.name);
          if (!found) return found.error();
          if (*found && (*found)->source_hash == clip.record.source_hash) return (*found)->id;
        }
        return archive.insert_clip(clip, replace);
      });
}

// Who this process is among the workers sharing an archive: host, process and a random part.
std::string worker_id() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::random_device random;
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + std::to_string(random());
}

// A source whose text is read already (from its file, or sent to the server).
Prepared prepare_text(const SourceItem& item, const std::string& text, const std::string& asf_text,
                      const std::optional<store::ClipRecord>& existing,
                      const IngestOptions& options, const codec::Codec& codec,
                      ModelLibrary& library) {
  Prepared out;
  out.result.name = item.name;
  out.result.path = item.path;
  auto fail = [&](const std::string& reason) {
    out.result.outcome = IngestOutcome::kFailed;
    out.result.reason = reason;
    return std::move(out);
  };
  // Both files of an ASF/AMC pair make up its content.
  const std::string source_hash =
      item.asf_path.empty() ? content_hash_hex(text)
                            : content_hash_hex(content_hash_hex(asf_text) + content_hash_hex(text));
  if (existing) {
    if (existing->source_hash == source_hash) {
      out.result.outcome = IngestOutcome::kUnchanged;
      out.result.frames = existing->frames;
      return out;
    }
    if (!options.replace) {
      out.result.conflict = true;
      return fail(item.path + ": clip '" + item.name + "' is already archived in collection '" +
                  options.collection + "' from different content (give --replace to replace it)");
    }
  }

  auto motion = item.asf_path.empty() ? io::read_bvh(text, item.path)
                                      : io::read_asf_amc(asf_text, item.asf_path, text, item.path);
  if (!motion) return fail(motion.error().message);
  std::string units = options.units;
  if (units.empty()) {
    const UnitGuess guess = detect_units(motion->skeleton, motion->clip);
    if (!guess.unit.empty()) {
      units = guess.unit;
      out.result.units_detected = true;
    } else {
      out.result.warning = implausible_size_warning(item.path, guess);
    }
  }
  out.result.units = units;
  auto target = options.target.resolve(units, out.result.units_detected);
  if (!target) return fail(item.path + ": " + target.error().message);

  const codec::EncodeContext context =
      options.shared_models ? library.context() : codec::EncodeContext{};
  motion::Clip decoded;
  auto encoded = encode_checked(codec, motion->skeleton, motion->clip, *target, context, &decoded);
  if (!encoded) return fail(item.path + ": " + encoded.error().message);
  // Later clips of this ingest may use this clip's models (each clip stores every model it
  // names, so its transaction stands alone).
  if (options.shared_models) library.add(encoded->models);

  store::NewClip clip;
  store::ClipRecord& r = clip.record;
  r.name = item.name;
  r.collection = options.collection;
  r.source_path = item.path;
  r.source_format = motion->format;
  r.source_hash = source_hash;
  r.source_bytes = static_cast<std::int64_t>(text.size() + asf_text.size());
  r.frames = static_cast<std::int64_t>(motion->clip.frame_count);
  r.frame_time_s = motion->clip.frame_time_s;
  r.channels = motion->source_channel_count;
  r.raw_f32_bytes = 4 * static_cast<std::int64_t>(motion->source_channel_count) * r.frames;
  r.units = units;
  r.units_detected = out.result.units_detected;
  r.codec = encoded->codec;
  r.codec_variant = encoded->variant;
  r.error_target_kind = target->kind_name();
  r.error_target = target->value;
  r.max_err = encoded->achieved.max_err;
  r.mean_err = encoded->achieved.mean_err;
  r.distortion = encoded->achieved.d;
  r.shell_distance = target->shell_distance;
  r.tolerance_cap = target->tolerance_cap;
  r.metric_max_err = encoded->achieved.metric_max_err;
  clip.search_features = search_features_for(motion->skeleton, decoded);  // from our own frames
  clip.skeleton = std::move(motion->skeleton);
  clip.header = std::move(encoded->header);
  clip.euler_anchor_bytes = static_cast<std::int64_t>(encoded->euler_anchor_bytes);
  for (codec::EncodedBlock& b : encoded->blocks) {
    clip.blocks.push_back(
        {std::move(b.stream), b.first_frame, b.frame_count, std::move(b.payload)});
  }
  for (codec::EncodedModel& m : encoded->models) {
    clip.models.push_back({std::move(m.content_hash), std::move(m.topology_hash), m.components,
                           std::move(m.payload)});
  }
  for (const codec::EncodedSegment& g : encoded->segments)
    clip.segments.push_back({g.first_frame, g.frame_count, g.model, g.variant});
  out.result.outcome = existing ? IngestOutcome::kReplaced : IngestOutcome::kArchived;
  out.result.frames = r.frames;
  out.result.raw_f32_bytes = r.raw_f32_bytes;
  out.result.max_err = r.max_err;
  out.result.distortion = r.distortion;
  out.result.shell_distance = r.shell_distance;
  out.result.metric_max_err = r.metric_max_err;
  out.clip = std::move(clip);
  return out;
}

Prepared prepare(const SourceItem& item, const std::optional<store::ClipRecord>& existing,
                 const IngestOptions& options, const codec::Codec& codec, ModelLibrary& library) {
  auto failed = [&](const std::string& reason) {
    Prepared out;
    out.result.name = item.name;
    out.result.path = item.path;
    out.result.outcome = IngestOutcome::kFailed;
    out.result.reason = reason;
    return out;
  };
  if (!item.problem.empty()) return failed(item.path + ": " + item.problem);
  auto text = io::read_file_text(item.path);
  if (!text) return failed(text.error().message);
  std::string asf_text;
  if (!item.asf_path.empty()) {
    auto asf = io::read_file_text(item.asf_path);
    if (!asf) return failed(asf.error().message);
    asf_text = std::move(*asf);
  }
  return prepare_text(item, *text, asf_text, existing, options, codec, library);
}

// The size of a file, 0 when it is not there (its read fails later, with the reason).
std::int64_t file_bytes(const std::string& path) {
  if (path.empty()) return 0;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : static_cast<std::int64_t>(size);
}

}  // namespace

IngestSummary ingest(store::Archive& archive, const std::vector<std::string>& paths,
                     const IngestOptions& options, const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  IngestSummary summary;
  std::vector<SourceItem> items = scan_sources(paths, options.asf);
  // Two sources of one run under one name would overwrite each other: the later ones fail.
  {
    std::unordered_map<std::string, std::string> first_path;
    for (SourceItem& item : items) {
      auto [it, fresh] = first_path.emplace(item.name, item.path);
      if (!fresh && item.problem.empty()) {
        item.problem =
            "clip name '" + item.name + "' is also that of " + it->second + " in this ingest";
      }
    }
  }
  const std::unique_ptr<codec::Codec> codec = codec::make_codec(options.codec);
  ModelLibrary library;
  if (options.shared_models) {
    if (Status st = library.load(archive); !st) {
      summary.error = st.error().message;
      return summary;
    }
  }

  // Existing clips are looked up by the writer's connection before the workers start.
  std::vector<std::optional<store::ClipRecord>> existing(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    auto found = archive.find_clip(options.collection, items[i].name);
    if (found) existing[i] = std::move(*found);
  }
  std::vector<std::int64_t> source_bytes(items.size(), 0);
  std::int64_t source_bytes_total = 0;
  if (progress) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      source_bytes[i] = file_bytes(items[i].path) + file_bytes(items[i].asf_path);
      source_bytes_total += source_bytes[i];
    }
  }

  const int jobs = std::max(
      1, options.jobs > 0 ? options.jobs : static_cast<int>(std::thread::hardware_concurrency()));
  // Workers run at most `window` items ahead of the writer, which bounds memory: item i waits
  // in slot i % window, which the writer emptied when it took item i - window.
  const std::size_t window = static_cast<std::size_t>(jobs) * 2;
  std::vector<std::optional<Prepared>> slots(window);
  std::mutex mutex;
  std::condition_variable produced, consumed;
  std::size_t next_item = 0, next_commit = 0;

  // Claims go through a connection of their own, shared by the workers (a claim is one short
  // transaction); an in-memory archive has no other process to share it with.
  std::unique_ptr<store::Archive> claims;
  if (auto another = archive.reopen()) claims = std::move(*another);
  std::mutex claims_mutex;
  const std::string me = worker_id();
  Retries retries;
  // Claims a new clip (or one to replace) for this worker; false when another worker has it.
  auto claim = [&](std::size_t i, Prepared& p) {
    if (!claims || (existing[i] && !options.replace)) return true;
    std::lock_guard lock(claims_mutex);
    // Retrying is safe: a claim this worker holds already is its own again.
    auto ours = retries.run<bool>(*claims, items[i].path, p.result.notes, [&](int) {
      return claims->claim_source(options.collection, items[i].name, me, options.claim_lease_s);
    });
    if (!ours || !*ours) {
      p.result.name = items[i].name;
      p.result.path = items[i].path;
      p.result.outcome = ours ? IngestOutcome::kClaimedElsewhere : IngestOutcome::kFailed;
      p.result.reason =
          ours ? "another ingest worker has it" : items[i].path + ": " + ours.error().message;
      return false;
    }
    p.claimed = true;
    // Another worker may have archived it since this run looked.
    auto found = claims->find_clip(options.collection, items[i].name);
    if (found && found->has_value()) existing[i] = std::move(*found);
    return true;
  };

  auto worker = [&] {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock lock(mutex);
        consumed.wait(
            lock, [&] { return next_item >= items.size() || next_item < next_commit + window; });
        if (next_item >= items.size()) return;
        i = next_item++;
      }
      Prepared p;
      try {
        if (claim(i, p)) {
          const bool claimed = p.claimed;
          std::vector<std::string> notes = std::move(p.result.notes);
          p = prepare(items[i], existing[i], options, *codec, library);
          p.claimed = claimed;
          p.result.notes = std::move(notes);
        }
      } catch (const std::exception& e) {  // e.g. bad_alloc on a clip too large for this machine
        p.result.name = items[i].name;
        p.result.path = items[i].path;
        p.result.outcome = IngestOutcome::kFailed;
        p.result.reason = items[i].path + ": " + e.what();
      }
      {
        std::lock_guard lock(mutex);
        slots[i % window] = std::move(p);
      }
      produced.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(items.size())); ++t)
    threads.emplace_back(worker);

  std::int64_t source_bytes_done = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    Prepared p;
    {
      std::unique_lock lock(mutex);
      std::optional<Prepared>& slot = slots[i % window];
      produced.wait(lock, [&] { return slot.has_value(); });
      p = std::move(*slot);
      slot.reset();
      next_commit = i + 1;
    }
    consumed.notify_all();
    bool inserted = false;
    if (p.clip) {
      auto id = insert_retried(archive, *p.clip, options.replace, retries, p.result);
      inserted = id.ok();
      if (!id) {
        p.result.outcome = IngestOutcome::kFailed;
        p.result.reason = p.result.path + ": " + id.error().message;
      }
    }
    // The insert dropped the claim; otherwise it is given back for another worker (a failure
    // to give it back leaves it to expire).
    if (p.claimed && !inserted) (void)archive.release_claim(options.collection, p.result.name, me);
    switch (p.result.outcome) {
      case IngestOutcome::kArchived:
      case IngestOutcome::kReplaced:
        ++summary.archived;
        summary.frames += p.result.frames;
        summary.raw_f32_bytes += p.result.raw_f32_bytes;
        break;
      case IngestOutcome::kUnchanged:
        ++summary.unchanged;
        break;
      case IngestOutcome::kClaimedElsewhere:
        ++summary.claimed_elsewhere;
        break;
      case IngestOutcome::kFailed:
        ++summary.failed;
        break;
    }
    summary.files.push_back(std::move(p.result));
    if (progress) {
      source_bytes_done += source_bytes[i];
      progress({i + 1, items.size(), summary.frames,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                source_bytes_done, source_bytes_total, summary.failed});
    }
  }
  for (std::thread& t : threads) t.join();
  // A clip's stored bytes include its share of each model and skeleton it uses, and a later clip
  // of this ingest may have come to share one: the figures are read once every clip is in.
  for (IngestFileResult& r : summary.files) {
    if (r.outcome != IngestOutcome::kArchived && r.outcome != IngestOutcome::kReplaced) continue;
    auto stored = archive.find_clip(options.collection, r.name);
    if (stored && *stored) r.stored_bytes = (*stored)->stored_bytes;
    summary.stored_bytes += r.stored_bytes;
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

IngestFileResult ingest_text(store::Archive& archive, const SourceText& source,
                             const IngestOptions& options) {
  SourceItem item{source.name, source.path, source.asf_path, ""};
  auto fail = [&](const std::string& reason) {
    IngestFileResult r;
    r.name = source.name;
    r.path = source.path;
    r.reason = reason;
    return r;
  };
  if (Status st = options.validate(); !st) return fail(st.error().message);
  const std::unique_ptr<codec::Codec> codec = codec::make_codec(options.codec);
  ModelLibrary library;
  if (options.shared_models) {
    if (Status st = library.load(archive); !st) return fail(st.error().message);
  }
  auto found = archive.find_clip(options.collection, source.name);
  if (!found) return fail(found.error().message);
  Prepared p = prepare_text(item, source.text, source.asf_text, *found, options, *codec, library);
  if (p.clip) {
    auto id = archive.insert_clip(*p.clip, options.replace);
    if (!id) {
      p.result.outcome = IngestOutcome::kFailed;
      p.result.reason = source.path + ": " + id.error().message;
      p.result.conflict = id.error().code == ErrorCode::kConflict;
    } else {
      auto stored = archive.find_clip(options.collection, source.name);
      if (stored && *stored) p.result.stored_bytes = (*stored)->stored_bytes;
    }
  }
  return std::move(p.result);
}

}  // namespace mocarc::service
