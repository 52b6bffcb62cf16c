#include "service/range_writer.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

#include "service/decoded_frames.h"

namespace mocarc::service {

namespace {

// The pieces in flight, shared by the workers and the writing thread: a worker takes the next
// piece once fewer than `window` are waiting to be written, so memory stays bounded however long
// the range.
class PieceQueue {
 public:
  PieceQueue(std::size_t pieces, std::size_t window) : texts_(pieces), window_(window) {}

  // The next piece to make, or nothing once all are taken or the writing stopped.
  std::optional<std::size_t> take() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock,
                  [&] { return stopped_ || next_ >= texts_.size() || next_ < written_ + window_; });
    if (stopped_ || next_ >= texts_.size()) return std::nullopt;
    return next_++;
  }
  void finish(std::size_t piece, Result<std::string> text) {
    {
      std::lock_guard lock(mutex_);
      texts_[piece].emplace(std::move(text));
    }
    changed_.notify_all();
  }
  // Waits for piece `piece` (taken in order) and hands over its text.
  Result<std::string> wait_for(std::size_t piece) {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return texts_[piece].has_value(); });
    Result<std::string> text = std::move(*texts_[piece]);
    texts_[piece].reset();
    written_ = piece + 1;
    lock.unlock();
    changed_.notify_all();
    return text;
  }
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stopped_ = true;
    }
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::optional<Result<std::string>>> texts_;  // each empty until made
  std::size_t window_;
  std::size_t next_ = 0;
  std::size_t written_ = 0;
  bool stopped_ = false;
};

}  // namespace

std::vector<std::int64_t> range_cuts(std::span<const store::StoredBlock> blocks, std::int64_t first,
                                     std::int64_t count, std::int64_t min_frames) {
  const std::int64_t end = first + count;
  std::vector<std::int64_t> starts;
  for (const store::StoredBlock& block : blocks) {
    if (block.first_frame > first && block.first_frame < end) starts.push_back(block.first_frame);
  }
  std::sort(starts.begin(), starts.end());
  std::vector<std::int64_t> cuts{first};
  for (std::int64_t start : starts) {
    if (start - cuts.back() >= std::max<std::int64_t>(1, min_frames)) cuts.push_back(start);
  }
  if (count > 0) cuts.push_back(end);
  return cuts;
}

Status write_range(std::ostream& out, ExportFormat format, const store::ClipPayload& payload,
                   std::int64_t first, std::int64_t count, const RangeWriting& how) {
  const std::vector<std::int64_t> cuts =
      range_cuts(payload.blocks, first, count, how.min_piece_frames);
  const std::size_t pieces = cuts.size() - 1;
  const auto write_whole = [&]() -> Status {
    auto clip = decode_clip_frames(payload, payload.blocks, first, count);
    if (!clip) return clip.error();
    write_export(out, format, payload.skeleton, *clip, first);
    return Status::success();
  };
  if (pieces <= 1 || how.threads < 1) return write_whole();
  const ExportFormatter formatter(format, payload.skeleton, first, count);
  const auto workers = std::min<std::size_t>(static_cast<std::size_t>(how.threads), pieces);
  PieceQueue queue(pieces, workers + 1);
  const auto make_piece = [&](std::size_t piece) -> Result<std::string> {
    const std::int64_t piece_first = cuts[piece];
    auto clip =
        decode_clip_frames(payload, payload.blocks, piece_first, cuts[piece + 1] - piece_first);
    if (!clip) return clip.error();
    std::string text;
    if (piece == 0) formatter.append_head(text, clip->frame_time_s);
    formatter.append_frames(text, *clip, piece_first, 0, clip->frame_count, {});
    if (piece + 1 == pieces) formatter.append_tail(text);
    return text;
  };
  // An exception (out of memory) must not leave its thread: it becomes the piece's error.
  const auto make_pieces = [&] {
    while (const std::optional<std::size_t> piece = queue.take()) {
      try {
        queue.finish(*piece, make_piece(*piece));
      } catch (const std::exception& e) {
        queue.finish(
            *piece, make_error(ErrorCode::kIo, std::string("writing frames ") +
                                                   std::to_string(cuts[*piece]) + ": " + e.what()));
      }
    }
  };
  std::vector<std::thread> pool;
  // Stops and joins the workers however this function leaves.
  struct JoinOnExit {
    PieceQueue& queue;
    std::vector<std::thread>& pool;
    ~JoinOnExit() {
      queue.stop();
      for (std::thread& worker : pool) worker.join();
    }
  } join_on_exit{queue, pool};
  pool.reserve(workers);
  try {
    for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(make_pieces);
  } catch (const std::system_error&) {
    if (pool.empty()) return write_whole();  // no thread could start: all on this one
  }
  Status status;
  for (std::size_t piece = 0; piece < pieces; ++piece) {
    Result<std::string> text = queue.wait_for(piece);
    if (!text) {
      status = text.error();
      break;
    }
    out.write(text->data(), static_cast<std::streamsize>(text->size()));
  }
  return status;
}

}  // namespace mocarc::service
