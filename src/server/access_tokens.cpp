#include "server/access_tokens.h"

#include <openssl/crypto.h>
#include <openssl/sha.h>

#include "io/file_text.h"

namespace mocarc::server {

namespace {

std::array<std::uint8_t, 32> digest_of(std::string_view token) {
  std::array<std::uint8_t, 32> out{};
  SHA256(reinterpret_cast<const unsigned char*>(token.data()), token.size(), out.data());
  return out;
}

bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\r'; }

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

}  // namespace

Result<AccessTokens> AccessTokens::load(const std::string& path) {
  auto text = io::read_file_text(path);
  if (!text) return text.error();
  return parse(*text, path);
}

Result<AccessTokens> AccessTokens::parse(std::string_view text, const std::string& path) {
  AccessTokens tokens;
  int line_number = 0;
  while (!text.empty()) {
    const std::size_t newline = text.find('\n');
    std::string_view line = text.substr(0, newline);
    text = newline == std::string_view::npos ? std::string_view() : text.substr(newline + 1);
    ++line_number;
    line = line.substr(0, line.find('#'));
    const std::vector<std::string_view> w = words(line);
    if (w.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    if (w.size() != 3) {
      return make_error(ErrorCode::kInvalidInput, where + "expected 'TOKEN SCOPE NAME', found " +
                                                      std::to_string(w.size()) + " words");
    }
    if (w[1] != "read" && w[1] != "write") {
      return make_error(ErrorCode::kInvalidInput,
                        where + "scope '" + std::string(w[1]) + "' is not read or write");
    }
    if (w[0].size() < 16) {
      return make_error(ErrorCode::kInvalidInput,
                        where + "the token is shorter than 16 characters (too easy to guess)");
    }
    const auto digest = digest_of(w[0]);
    for (const Entry& e : tokens.entries_) {
      if (e.digest == digest) {
        return make_error(ErrorCode::kInvalidInput, where + "the token of " + std::string(w[2]) +
                                                        " is also that of " + e.name);
      }
    }
    tokens.entries_.push_back(
        {digest, w[1] == "write" ? Scope::kWrite : Scope::kRead, std::string(w[2])});
  }
  if (tokens.entries_.empty()) {
    return make_error(ErrorCode::kInvalidInput,
                      path + ": no tokens (every request would be refused)");
  }
  return tokens;
}

std::optional<AccessTokens::Match> AccessTokens::check(std::string_view authorization) const {
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.size() <= kBearer.size()) return std::nullopt;
  // The scheme is case-insensitive (RFC 7235).
  for (std::size_t i = 0; i < kBearer.size(); ++i) {
    const char a = authorization[i], b = kBearer[i];
    if ((a | 0x20) != (b | 0x20)) return std::nullopt;
  }
  std::string_view token = authorization.substr(kBearer.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  const auto digest = digest_of(token);
  const Entry* found = nullptr;
  for (const Entry& e : entries_) {  // no early exit: every entry costs the same
    const bool equal = CRYPTO_memcmp(e.digest.data(), digest.data(), digest.size()) == 0;
    if (equal) found = &e;
  }
  if (!found) return std::nullopt;
  return Match{found->scope, found->name};
}

}  // namespace mocarc::server
