// SPDX-License-Identifier: MIT
// SourceFactory: the table of source kinds, URI scheme → maker. main.cpp fills it, so a new
// kind of source is one add() line there.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::daemon {

class SourceFactory {
 public:
  using Maker = std::function<std::unique_ptr<drivers::Source>(const drivers::SourceUri&,
                                                               const drivers::Clock&)>;

  /// Registers `scheme` ("replay", "serial", …); a second add() of a scheme replaces it.
  void add(std::string scheme, Maker maker);
  /// Builds the source; throws drivers::UriError for an unknown scheme (listing the known
  /// ones) and whatever the maker throws for bad options.
  [[nodiscard]] std::unique_ptr<drivers::Source> make(const drivers::SourceUri& uri,
                                                      const drivers::Clock& clock) const;
  /// "replay, serial, sim".
  [[nodiscard]] std::string schemes() const;

 private:
  std::map<std::string, Maker> makers_;
};

}  // namespace quatd::daemon
