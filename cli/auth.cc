// Bearer tokens and the failed-attempt limit of `mocapdb serve`: see auth.h.
#include "cli/auth.h"

#include <cmath>
#include <utility>

namespace mocapdb::cli {

Authenticator::Authenticator(std::optional<TokenTable> tokens, Role open_role, AuthOptions options)
    : tokens_(std::move(tokens)), open_role_(open_role), options_(options) {}

bool Authenticator::enabled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tokens_.has_value();
}

size_t Authenticator::token_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tokens_ ? tokens_->size() : 0;
}

void Authenticator::Replace(TokenTable tokens) {
  std::lock_guard<std::mutex> lock(mu_);
  tokens_ = std::move(tokens);
}

void Authenticator::Prune(Clock::time_point now) {
  const auto window = std::chrono::duration<double>(options_.window_seconds);
  for (auto it = failures_.begin(); it != failures_.end();) {
    it = now - it->second.since >= window ? failures_.erase(it) : std::next(it);
  }
}

AuthDecision Authenticator::Check(std::string_view authorization, const std::string& client,
                                  Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  AuthDecision decision;
  if (!tokens_) {
    decision.role = open_role_;
    return decision;
  }
  const auto window = std::chrono::duration<double>(options_.window_seconds);
  auto it = failures_.find(client);
  if (it != failures_.end() && now - it->second.since >= window) {
    failures_.erase(it);
    it = failures_.end();
  }
  if (it != failures_.end() && it->second.count >= options_.max_failures) {
    const double left =
        options_.window_seconds - std::chrono::duration<double>(now - it->second.since).count();
    decision.status = 429;
    decision.retry_after_seconds = std::max(1, static_cast<int>(std::ceil(left)));
    decision.error = "too many failed attempts from " + client + ": try again in " +
                     std::to_string(decision.retry_after_seconds) + " s";
    return decision;
  }
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.empty()) {
    decision.status = 401;
    decision.error = "this server needs a token: send the header Authorization: Bearer TOKEN";
    return decision;
  }
  Role role = Role::kNone;
  if (authorization.substr(0, kBearer.size()) == kBearer) {
    role = tokens_->Find(authorization.substr(kBearer.size()));
  }
  if (role != Role::kNone) {
    decision.role = role;
    return decision;
  }
  if (it == failures_.end()) {
    if (failures_.size() >= options_.max_tracked) Prune(now);
    it = failures_.emplace(client, Failures{0, now}).first;
  }
  ++it->second.count;
  decision.status = 401;
  decision.failed_attempt = true;
  decision.error = authorization.substr(0, kBearer.size()) == kBearer
                       ? "the token is not valid on this server"
                       : "the Authorization header must be `Bearer TOKEN`";
  return decision;
}

}  // namespace mocapdb::cli
