#include "marc/security/grants.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace marc::security {

std::string_view to_string(Protection p) {
  switch (p) {
    case Protection::kNone:
      return "none";
    case Protection::kSign:
      return "sign";
    case Protection::kEncrypt:
      return "encrypt";
  }
  return "?";
}

Protection parse_protection(std::string_view s, std::string_view origin) {
  if (s == "none") return Protection::kNone;
  if (s == "sign") return Protection::kSign;
  if (s == "encrypt") return Protection::kEncrypt;
  throw std::invalid_argument(std::string(origin) + ": '" + std::string(s) +
                              "' is not a protection; use none | sign | encrypt");
}

Grant grant_of(std::string_view role) {
  if (std::find(roles().begin(), roles().end(), role) == roles().end()) {
    std::string known;
    for (auto r : roles()) known += (known.empty() ? "" : " ") + std::string(r);
    throw std::invalid_argument("security: role '" + std::string(role) + "' has no grants; the roles are " + known);
  }
  // launch: the supervisor's process also watches the whole system (marc chaos's observer).
  const bool reads_all = role == kOperatorRole || role == kObserverRole || role == bus::kLaunchRole;
  Grant g;
  for (const auto& t : topic_grants()) {
    const auto has = [role](const std::vector<std::string_view>& v) {
      return std::find(v.begin(), v.end(), role) != v.end();
    };
    if (has(t.writers)) g.publish.emplace_back(t.topic);
    if (reads_all || has(t.readers)) g.subscribe.emplace_back(t.topic);
  }
  return g;
}

}  // namespace marc::security
