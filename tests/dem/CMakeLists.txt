chutelab_add_test(dem_tests
  SOURCES
    chute_test.cpp
    contact_test.cpp
    lists_test.cpp
    measure_test.cpp
    motion_test.cpp
    pair_scan_test.cpp
    walls_test.cpp
  DEPS chutelab::dem
)
