# Benchmarks print throughput; they are not tests. Figures with their machine: bench/baselines/.
add_executable(piv_bench piv_bench.cpp)
target_link_libraries(piv_bench PRIVATE chutelab::piv benchmark::benchmark)
chutelab_target_settings(piv_bench)

add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE chutelab::data_synthetic benchmark::benchmark)
chutelab_target_settings(synth_bench)
target_compile_definitions(synth_bench PRIVATE CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

add_executable(calib_bench calib_bench.cpp)
target_link_libraries(calib_bench PRIVATE chutelab::calib chutelab::data_synthetic benchmark::benchmark)
chutelab_target_settings(calib_bench)
target_compile_definitions(calib_bench PRIVATE CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

add_executable(ptv_bench ptv_bench.cpp)
target_link_libraries(ptv_bench PRIVATE chutelab::ptv chutelab::calib chutelab::data_synthetic
                                        opencv_core benchmark::benchmark OpenMP::OpenMP_CXX)
chutelab_target_settings(ptv_bench)
target_compile_definitions(ptv_bench PRIVATE CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

# Not a benchmark: the fit of the uncertainty's repeat gain and peak-ratio model
# (docs/piv_uncertainty.md).
add_executable(piv_uncertainty_fit piv_uncertainty_fit.cpp)
target_link_libraries(piv_uncertainty_fit PRIVATE chutelab::piv Ceres::ceres)
chutelab_target_settings(piv_uncertainty_fit)
target_compile_options(piv_uncertainty_fit PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>)
