// SPDX-License-Identifier: MIT
#include "quatd/daemon/source_factory.hpp"

#include <fmt/format.h>

namespace quatd::daemon {

void SourceFactory::add(std::string scheme, Maker maker) {
  makers_[std::move(scheme)] = std::move(maker);
}

std::string SourceFactory::schemes() const {
  std::string s;
  for (const auto& [k, v] : makers_)
    s += (s.empty() ? "" : ", ") + k;
  return s;
}

std::unique_ptr<drivers::Source> SourceFactory::make(const drivers::SourceUri& uri,
                                                     const drivers::Clock& clock) const {
  const auto it = makers_.find(uri.scheme);
  if (it == makers_.end()) {
    throw drivers::UriError(fmt::format("source URI '{}': unknown scheme '{}' (known: {})",
                                        uri.original, uri.scheme, schemes()));
  }
  auto src = it->second(uri, clock);
  if (!src)
    throw drivers::UriError(fmt::format("source URI '{}': could not be created", uri.original));
  return src;
}

}  // namespace quatd::daemon
