// SPDX-License-Identifier: MIT
// quatctl get / quatctl status [--socket PATH]: one ORIENTATION record, or the daemon's STATUS
// record, printed as the JSON the daemon sent (status indented for reading).
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "quatd/client/connection.hpp"

namespace quatd::quatctl {
namespace {

constexpr int kTimeoutMs = 5000;

struct QueryOptions {
  std::string socket = "/run/quatd/quatd.sock";
  bool compact = false;
};

std::string ask(const QueryOptions& o, std::string_view command, std::string_view answer) {
  auto conn = client::Connection::connect_unix(o.socket);
  conn.expect_greeting(kTimeoutMs);
  return conn.request(command, answer, kTimeoutMs);
}

}  // namespace

void add_query_commands(CLI::App& app) {
  auto get = std::make_shared<QueryOptions>();
  auto* g = app.add_subcommand("get", "print one orientation record from a running quatd");
  g->add_option("--socket", get->socket, "quatd's Unix socket (default /run/quatd/quatd.sock)");
  g->callback([get] { fmt::print("{}\n", ask(*get, R"({"cmd":"poll"})", "ORIENTATION")); });

  auto st = std::make_shared<QueryOptions>();
  auto* s = app.add_subcommand("status", "print a running quatd's health and counters");
  s->add_option("--socket", st->socket, "quatd's Unix socket (default /run/quatd/quatd.sock)");
  s->add_flag("--compact", st->compact, "one line, as the daemon sent it");
  s->callback([st] {
    const std::string line = ask(*st, R"({"cmd":"status"})", "STATUS");
    fmt::print("{}\n", st->compact ? line : nlohmann::json::parse(line).dump(2));
  });
}

}  // namespace quatd::quatctl
