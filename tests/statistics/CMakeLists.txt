breakup_test_folder(statistics)

# The statistics link without MPI and start no processes (docs/architecture.md): no MPI library in the
# kernels test's link, no MPI or process-spawning header or call in statistics/.
add_test(NAME Architecture.StatisticsLinkWithoutMpi
         COMMAND sh -c "! ldd '$<TARGET_FILE:statistics_statistics_kernels_test>' | grep -i mpi")
add_test(NAME Architecture.StatisticsSpawnNoProcesses
         COMMAND sh -c "! grep -nE 'mpi\\.h|spawn\\.h|boost/process|unistd\\.h|\\<(fork|vfork|execv?p?e?|system|popen)\\(' statistics/*.cpp statistics/*.hpp"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
