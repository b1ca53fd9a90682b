// SPDX-License-Identifier: MIT
// quatd_load_client: many quatd clients at once from one process, for scripts/bench-load.sh.
// Clients cycle through the formats and both encodings; every `full_every`-th streams every
// record, the others ask for `rate` Hz; every `slow_every`-th reads only once per second and
// every `stalled_every`-th never reads (both should lose their oldest records, nobody else).
// Prints figures, not verdicts. Usage:
//   quatd_load_client SOCKET CLIENTS SECONDS [rate=100] [full_every=4] [slow_every=10]
//                     [stalled_every=25]
#include <poll.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"

namespace {

using quatd::client::Connection;
using quatd::client::Message;

enum class Kind { kNormal, kSlow, kStalled };

struct Client {
  Connection conn;
  Kind kind = Kind::kNormal;
  bool full_rate = false;
  std::uint64_t records = 0;
  std::uint64_t gaps = 0;  ///< records missing between consecutive seq (full-rate clients)
  std::int64_t last_seq = -1;
  long dropped = 0;  ///< from the daemon's status for this client
};

std::int64_t seq_of(const Message& m) {
  if (m.kind == Message::Kind::kFrame) {
    const auto f = quatd::client::decode_frame(
        {reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    return f ? static_cast<std::int64_t>(f->seq) : -1;
  }
  const auto p = m.data.find("\"seq\":");
  if (p == std::string::npos) return -1;
  return std::strtoll(m.data.c_str() + p + 6, nullptr, 10);
}

void take(Client& c, const Message& m) {
  const std::int64_t s = seq_of(m);
  if (s < 0) return;  // an answer, not a record
  ++c.records;
  if (c.full_rate && c.last_seq >= 0 && s > c.last_seq + 1)
    c.gaps += static_cast<std::uint64_t>(s - c.last_seq - 1);
  c.last_seq = s;
}

void drain(Client& c) {
  Message m = c.conn.read(1);  // one recv: poll() said there is data
  while (m.kind == Message::Kind::kFrame || m.kind == Message::Kind::kLine) {
    take(c, m);
    m = c.conn.read(0);  // what is already buffered
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: quatd_load_client SOCKET CLIENTS SECONDS [rate] [full_every] "
                 "[slow_every] [stalled_every]\n");
    return 2;
  }
  const std::string sock = argv[1];
  const int n = std::atoi(argv[2]);
  const double seconds = std::atof(argv[3]);
  const double rate = argc > 4 ? std::atof(argv[4]) : 100.0;
  const int full_every = argc > 5 ? std::atoi(argv[5]) : 4;
  const int slow_every = argc > 6 ? std::atoi(argv[6]) : 10;
  const int stalled_every = argc > 7 ? std::atoi(argv[7]) : 25;
  const char* formats[] = {"quaternion", "matrix", "euler", "raw"};

  std::vector<Client> clients;
  clients.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Client c{Connection::connect_unix(sock)};
    c.conn.expect_greeting(10000);
    c.kind = (stalled_every > 0 && i % stalled_every == stalled_every - 1) ? Kind::kStalled
             : (slow_every > 0 && i % slow_every == slow_every - 1)        ? Kind::kSlow
                                                                           : Kind::kNormal;
    c.full_rate = full_every > 0 && i % full_every == 0;
    std::string cmd = std::string(R"({"cmd":"watch","format":")") + formats[i % 4] +
                      R"(","encoding":")" + ((i / 4) % 2 ? "binary" : "json") + "\"";
    if (!c.full_rate) cmd += ",\"rate\":" + std::to_string(rate);
    c.conn.send_line(cmd + "}");
    clients.push_back(std::move(c));
  }
  std::fprintf(stderr, "%d clients connected\n", n);

  const auto start = std::chrono::steady_clock::now();
  const auto until = start + std::chrono::duration<double>(seconds);
  auto next_slow = start;
  std::vector<pollfd> fds;
  std::vector<Client*> owners;
  while (std::chrono::steady_clock::now() < until) {
    const bool slow_turn = std::chrono::steady_clock::now() >= next_slow;
    if (slow_turn) next_slow += std::chrono::seconds(1);
    fds.clear();
    owners.clear();
    for (auto& c : clients) {
      if (c.kind == Kind::kStalled || (c.kind == Kind::kSlow && !slow_turn)) continue;
      fds.push_back({c.conn.fd(), POLLIN, 0});
      owners.push_back(&c);
    }
    if (::poll(fds.data(), fds.size(), 100) <= 0) continue;
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) drain(*owners[k]);
    }
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Each client's own drop count, from the daemon (status skips the backlog of records).
  for (auto& c : clients) {
    try {
      const auto s = nlohmann::json::parse(c.conn.request(R"({"cmd":"status"})", "STATUS", 30000));
      c.dropped = s.value("dropped", 0L);
    } catch (const std::exception& e) {
      c.dropped = -1;
    }
  }

  struct Sum {
    int clients = 0;
    std::uint64_t records = 0, gaps = 0;
    long dropped = 0, dropped_max = 0;
  } sums[3];
  std::uint64_t full_records = 0;
  int full_clients = 0;
  for (const auto& c : clients) {
    Sum& s = sums[static_cast<int>(c.kind)];
    ++s.clients;
    s.records += c.records;
    s.gaps += c.gaps;
    s.dropped += c.dropped;
    s.dropped_max = std::max(s.dropped_max, c.dropped);
    if (c.full_rate && c.kind == Kind::kNormal) {
      full_records += c.records;
      ++full_clients;
    }
  }
  const char* names[] = {"normal", "slow", "stalled"};
  std::printf("elapsed_s %.1f\n", elapsed);
  std::uint64_t total = 0;
  for (int k = 0; k < 3; ++k) {
    total += sums[k].records;
    std::printf(
        "%-8s clients %3d  records %10llu  seq_gaps %8llu  dropped_total %9ld  "
        "dropped_max_per_client %8ld\n",
        names[k], sums[k].clients, static_cast<unsigned long long>(sums[k].records),
        static_cast<unsigned long long>(sums[k].gaps), sums[k].dropped, sums[k].dropped_max);
  }
  std::printf("records_delivered %llu (%.0f/s)\n", static_cast<unsigned long long>(total),
              static_cast<double>(total) / elapsed);
  if (full_clients > 0)
    std::printf("full_rate_normal_clients %d  records_per_client_per_s %.0f\n", full_clients,
                static_cast<double>(full_records) / full_clients / elapsed);
  return 0;
}
