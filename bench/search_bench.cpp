// mocarc_search_bench: figures of search by example for docs/performance.md ("## Search").
//   mocarc_search_bench quality DB COLLECTION   labelled retrieval: each clip of an action with
//       at least 6 clips (names dataset-1_ACTION_STYLE_NNN) queries the rest of COLLECTION
//       (whole clips); P@1, P@5, mAP and the most frequent confusions in the top 5
//   mocarc_search_bench speed DB FRAMES         whole-clip and one-second range queries, one
//       thread, warm (features in memory), over the archive's features repeated under new ids
//       until the index holds FRAMES frames (the 2,000,000-frame archive without re-encoding)
//   mocarc_search_bench cost FILE...            per file: parse, reference encode + check, and
//       the features, so that their share of ingest time is seen
// Prints JSON.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "io/bvh_reader.h"
#include "search/motion_index.h"
#include "service/clip_codec.h"
#include "service/search.h"
#include "store/archive.h"

namespace {

using namespace mocarc;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// "dataset-1_walk-left_normal_003" -> "walk-left".
std::string action_of(const std::string& name) {
  const auto slash = name.rfind('/');
  const std::string base = slash == std::string::npos ? name : name.substr(slash + 1);
  const auto first = base.find('_');
  const auto second = base.find('_', first + 1);
  if (first == std::string::npos || second == std::string::npos) return base;
  return base.substr(first + 1, second - first - 1);
}

struct Loaded {
  search::MotionIndex index;
  std::vector<search::FeatureSequence> features;  // by index position
  std::int64_t frames = 0;
};

Loaded load(store::Archive& archive, const std::optional<std::string>& collection,
            std::int64_t want_frames) {
  Loaded out;
  auto rows = archive.load_search_features(collection);
  if (!rows) {
    std::fprintf(stderr, "%s\n", rows.error().message.c_str());
    std::exit(1);
  }
  std::vector<std::pair<store::StoredSearchFeatures, search::FeatureSequence>> usable;
  for (auto& row : *rows) {
    if (!row.present || row.features.empty()) continue;
    auto f = search::decode_features(row.features, row.name);
    if (!f) continue;
    usable.emplace_back(row, std::move(*f));
  }
  std::int64_t next_id = 1;
  do {
    for (const auto& [row, f] : usable) {
      search::IndexedClip c;
      c.clip_id = next_id++;
      c.skeleton_id = row.skeleton_id;
      c.collection = row.collection;
      c.name = row.name;
      c.frame_time_s = row.frame_time_s;
      c.frames = row.frames;
      out.index.add(c, f);
      out.features.push_back(f);
      out.frames += row.frames;
      if (want_frames > 0 && out.frames >= want_frames) break;
    }
  } while (want_frames > 0 && out.frames < want_frames && !usable.empty());
  return out;
}

int quality(store::Archive& archive, const std::string& collection) {
  Loaded l = load(archive, collection, 0);
  const auto& clips = l.index.clips();
  std::map<std::string, int> count;
  for (const auto& c : clips) ++count[action_of(c.name)];
  double p1 = 0, p5 = 0, map = 0;
  int queries = 0;
  std::map<std::pair<std::string, std::string>, int> confusions;
  std::map<std::string, std::pair<double, int>> p5_by_action;
  for (std::size_t q = 0; q < clips.size(); ++q) {
    const std::string action = action_of(clips[q].name);
    if (count[action] < 6) continue;
    search::MatchFilter filter;
    filter.exclude_clip = clips[q].clip_id;
    const auto& f = l.features[q];
    // Every other clip ranked, for average precision; the candidate stage keeps 48 for DTW.
    const auto matches =
        l.index.match_clips(search::make_query(f, 0, f.samples), clips.size() - 1, filter);
    int relevant_seen = 0;
    double ap = 0;
    int hits5 = 0;
    for (std::size_t r = 0; r < matches.size(); ++r) {
      const std::string got = action_of(clips[matches[r].clip].name);
      const bool same = got == action;
      if (same) {
        ++relevant_seen;
        ap += static_cast<double>(relevant_seen) / static_cast<double>(r + 1);
      }
      if (r == 0 && same) p1 += 1;
      if (r < 5) {
        hits5 += same;
        if (!same) ++confusions[{action, got}];
      }
    }
    const int relevant = count[action] - 1;
    map += relevant > 0 ? ap / relevant : 0.0;
    p5 += hits5 / 5.0;
    p5_by_action[action].first += hits5 / 5.0;
    p5_by_action[action].second += 1;
    ++queries;
  }
  std::vector<std::pair<int, std::pair<std::string, std::string>>> top;
  for (const auto& [pair, n] : confusions) top.push_back({n, pair});
  std::sort(top.rbegin(), top.rend());
  nlohmann::json doc;
  doc["queries"] = queries;
  doc["clips"] = clips.size();
  doc["p_at_1"] = queries ? p1 / queries : 0.0;
  doc["p_at_5"] = queries ? p5 / queries : 0.0;
  doc["map"] = queries ? map / queries : 0.0;
  for (const auto& [action, v] : p5_by_action) doc["p_at_5_by_action"][action] = v.first / v.second;
  nlohmann::json conf = nlohmann::json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(top.size(), 8); ++i)
    conf.push_back(
        {{"query", top[i].second.first}, {"found", top[i].second.second}, {"times", top[i].first}});
  doc["top5_confusions"] = conf;
  std::printf("%s\n", doc.dump(2).c_str());
  return 0;
}

double median_ms(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : 1000.0 * v[v.size() / 2];
}

int speed(store::Archive& archive, std::int64_t frames) {
  auto t0 = Clock::now();
  Loaded l = load(archive, std::nullopt, frames);
  const double build_s = seconds_since(t0);
  const auto& clips = l.index.clips();
  std::vector<double> whole, range;
  const std::size_t step = std::max<std::size_t>(1, clips.size() / 25);
  for (std::size_t q = 0; q < clips.size() && whole.size() < 25; q += step) {
    const auto& f = l.features[q];
    search::MatchFilter filter;
    filter.exclude_clip = clips[q].clip_id;
    auto t = Clock::now();
    const auto m = l.index.match_clips(search::make_query(f, 0, f.samples), 10, filter);
    whole.push_back(seconds_since(t));
    if (f.samples >= 10) {
      t = Clock::now();
      const auto r = l.index.match_ranges(search::make_query(f, f.samples / 2 - 2, 5), 10, filter);
      range.push_back(seconds_since(t));
    }
  }
  nlohmann::json doc;
  doc["frames"] = l.frames;
  doc["clips"] = clips.size();
  doc["samples"] = l.index.samples();
  doc["index_build_s"] = build_s;
  doc["whole_clip_median_ms"] = median_ms(whole);
  doc["whole_clip_max_ms"] =
      whole.empty() ? 0.0 : 1000.0 * *std::max_element(whole.begin(), whole.end());
  doc["range_1s_median_ms"] = median_ms(range);
  doc["range_1s_max_ms"] =
      range.empty() ? 0.0 : 1000.0 * *std::max_element(range.begin(), range.end());
  doc["queries"] = whole.size();
  std::printf("%s\n", doc.dump(2).c_str());
  return 0;
}

int cost(const std::vector<std::string>& files) {
  const auto codec = codec::make_codec("reference");
  double encode_s = 0, feature_s = 0, parse_s = 0;
  std::int64_t frames = 0;
  for (const std::string& path : files) {
    auto t = Clock::now();
    auto file = io::read_bvh_file(path);
    parse_s += seconds_since(t);
    if (!file) continue;
    auto target = codec::ErrorTarget{};
    target.kind = codec::ErrorTargetKind::kTolerance;
    target.value = 1.0;  // 1 cm on Bandai and xia, 1 unit on CMU
    motion::Clip decoded;
    t = Clock::now();
    auto encoded =
        service::encode_checked(*codec, file->skeleton, file->clip, target, {}, &decoded);
    encode_s += seconds_since(t);
    if (!encoded) continue;
    t = Clock::now();
    const auto f = service::search_features_for(file->skeleton, decoded);
    feature_s += seconds_since(t);
    frames += static_cast<std::int64_t>(file->clip.frame_count);
  }
  nlohmann::json doc = {{"files", files.size()},
                        {"frames", frames},
                        {"parse_s", parse_s},
                        {"reference_encode_and_check_s", encode_s},
                        {"features_s", feature_s},
                        {"features_share_of_parse_encode", feature_s / (parse_s + encode_s)}};
  std::printf("%s\n", doc.dump(2).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: mocarc_search_bench quality DB COLLECTION | speed DB FRAMES | cost FILE...\n");
    return 2;
  }
  const std::string mode = argv[1];
  if (mode == "cost") return cost(std::vector<std::string>(argv + 2, argv + argc));
  auto archive = store::Archive::open(argv[2], store::Archive::OpenMode::kMustExist);
  if (!archive) {
    std::fprintf(stderr, "%s\n", archive.error().message.c_str());
    return 1;
  }
  if (mode == "quality" && argc >= 4) return quality(**archive, argv[3]);
  if (mode == "speed" && argc >= 4) return speed(**archive, std::stoll(argv[3]));
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
