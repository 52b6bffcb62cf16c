// Who may do what: a tokens file of lines `TOKEN SCOPE NAME` (scope `read` or `write`; a write
// token may also read; '#' starts a comment). Requests carry `Authorization: Bearer TOKEN`.
// Tokens are kept only as SHA-256 digests, compared in constant time against every entry, so
// neither the comparison's time nor a memory dump gives one away; they are never logged.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace mocarc::server {

enum class Scope { kRead, kWrite };

class AccessTokens {
 public:
  // A malformed line is a kInvalidInput error "FILE:LINE: ..."; an empty file is one too
  // (it would lock everyone out).
  static Result<AccessTokens> load(const std::string& path);
  static Result<AccessTokens> parse(std::string_view text, const std::string& path);

  struct Match {
    Scope scope;
    std::string name;  // who, for the log's sake
  };
  // The entry for an Authorization header's value, if it is a known bearer token.
  std::optional<Match> check(std::string_view authorization) const;

  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::array<std::uint8_t, 32> digest;
    Scope scope;
    std::string name;
  };
  std::vector<Entry> entries_;
};

// Whether a request of this scope may go ahead with a token of that one.
inline bool allows(Scope granted, Scope needed) {
  return granted == Scope::kWrite || needed == Scope::kRead;
}

}  // namespace mocarc::server
