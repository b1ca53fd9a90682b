# SPDX-License-Identifier: MIT
quatd_test(client_record_test SOURCES record_test.cpp connection_test.cpp LIBS quatd::client)
quatd_test(client_shm_ring_test SOURCES shm_ring_test.cpp LIBS quatd::client Threads::Threads)
