# SPDX-License-Identifier: MIT
# quatd::sim: replay, synthetic motion with truth, device emulation (pty, register models).
add_subdirectory(chips)
