// SPDX-License-Identifier: MIT
// Runs a function in a forked child whose seccomp filter kills it at the first call of any of
// the banned system calls: a deterministic check that a code path makes none of them (a
// count, unlike a timing, cannot be flaky). Linux only; needs no privilege (no_new_privs).
#pragma once

#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace quatd::testing {

#if defined(__x86_64__)
inline constexpr std::uint32_t kAuditArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
inline constexpr std::uint32_t kAuditArch = AUDIT_ARCH_AARCH64;
#else
inline constexpr std::uint32_t kAuditArch = 0;  // unknown: the filter bans nothing
#endif

/// How the child ended. kUnavailable: the filter could not be installed (a sandbox that
/// forbids seccomp), so nothing was checked.
enum class BanOutcome { kClean, kBannedCall, kFailed, kUnavailable };

inline constexpr int kNoFilterStatus = 77;

/// Runs `body` in a child with `banned` (syscall numbers) fatal; the child's exit status is
/// `body`'s result (true = 0). kBannedCall when it made a banned call (killed by SIGSYS).
/// `in_parent` runs in the parent once the child exists (e.g. to close the parent's copy of a
/// descriptor that the child is to close for good: the two share one open file).
inline BanOutcome run_with_syscalls_banned(const std::vector<long>& banned,
                                           const std::function<bool()>& body,
                                           const std::function<void()>& in_parent = {}) {
  const pid_t pid = ::fork();
  if (pid < 0) return BanOutcome::kFailed;
  if (pid > 0 && in_parent) in_parent();
  if (pid == 0) {
    std::vector<sock_filter> prog;
    const auto op = [&](std::uint16_t code, std::uint32_t k, std::uint8_t jt = 0,
                        std::uint8_t jf = 0) {
      prog.push_back(sock_filter{code, jt, jf, k});
    };
    op(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch));
    op(BPF_JMP | BPF_JEQ | BPF_K, kAuditArch, 1, 0);
    op(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    op(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr));
    for (const long nr : banned) {
      op(BPF_JMP | BPF_JEQ | BPF_K, static_cast<std::uint32_t>(nr), 0, 1);
      op(BPF_RET | BPF_K, SECCOMP_RET_KILL_PROCESS);
    }
    op(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    const sock_fprog fprog{static_cast<unsigned short>(prog.size()), prog.data()};
    if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 ||
        ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &fprog) != 0)
      ::_exit(kNoFilterStatus);
    ::_exit(body() ? 0 : 1);
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return BanOutcome::kFailed;
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGSYS) return BanOutcome::kBannedCall;
  if (WIFEXITED(status) && WEXITSTATUS(status) == kNoFilterStatus) return BanOutcome::kUnavailable;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? BanOutcome::kClean : BanOutcome::kFailed;
}

/// The calls that wait for readiness: poll, ppoll, select, pselect6 (where they exist).
inline std::vector<long> readiness_syscalls() {
  return {
#ifdef SYS_poll
      SYS_poll,
#endif
#ifdef SYS_select
      SYS_select,
#endif
      SYS_ppoll, SYS_pselect6};
}

}  // namespace quatd::testing
