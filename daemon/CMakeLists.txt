# SPDX-License-Identifier: MIT
# quatd::daemon and the quatd executable.
