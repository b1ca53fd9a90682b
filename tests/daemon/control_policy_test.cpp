// SPDX-License-Identifier: MIT
// Control gating by peer credentials, with real SO_PEERCRED from a socketpair.
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "quatd/daemon/control_policy.hpp"

namespace quatd::daemon {
namespace {

TEST(PeerCredentials, SocketPairReportsThisProcess) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  const auto c = peer_credentials(sv[0]);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->pid, ::getpid());
  EXPECT_EQ(c->uid, ::geteuid());
  EXPECT_EQ(c->gid, ::getegid());
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(PeerCredentials, NotASocketGivesNothing) {
  EXPECT_FALSE(peer_credentials(-1));
}

TEST(ControlPolicy, DisabledRefusesEveryone) {
  ControlPolicy p;
  p.uids = {::geteuid()};
  const PeerCredentials me{::getpid(), ::geteuid(), ::getegid()};
  const auto why = control_refusal(p, Transport::kUnix, me);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("disabled"), std::string::npos);
}

TEST(ControlPolicy, AllowedUidOrGidPasses) {
  ControlPolicy p;
  p.enabled = true;
  p.uids = {1234};
  EXPECT_FALSE(control_refusal(p, Transport::kUnix, PeerCredentials{1, 1234, 99}));
  p.uids.clear();
  p.gids = {99};
  EXPECT_FALSE(control_refusal(p, Transport::kUnix, PeerCredentials{1, 1234, 99}));
}

TEST(ControlPolicy, OtherPeersAreRefusedWithTheirIds) {
  ControlPolicy p;
  p.enabled = true;
  p.uids = {1000};
  p.gids = {27};
  const auto why = control_refusal(p, Transport::kUnix, PeerCredentials{1, 1001, 1001});
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("uid 1001"), std::string::npos);
  EXPECT_TRUE(control_refusal(p, Transport::kUnix, std::nullopt));
}

TEST(ControlPolicy, TcpIsAlwaysRefused) {
  ControlPolicy p;
  p.enabled = true;
  p.uids = {0, 1000};
  const auto why = control_refusal(p, Transport::kTcp, PeerCredentials{1, 0, 0});
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("TCP"), std::string::npos);
}

}  // namespace
}  // namespace quatd::daemon
