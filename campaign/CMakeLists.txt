# breakup::campaign: the command line, the campaign driver (the farm) and its worker processes, and the run of
# scripts/report.py. OpenMPI's C API for the MPI backend (campaign/mpi_backend.cpp); no other module links MPI.
find_package(MPI REQUIRED COMPONENTS C)
breakup_module(campaign DEPS breakup::statistics breakup::io Boost::program_options Boost::filesystem
                             Threads::Threads MPI::MPI_C)

# The version stored with every result: project version plus the commit the build came from, stamped at
# every build (cmake/write_version.cmake), not once at configure time.
set(breakup_version_header ${CMAKE_CURRENT_BINARY_DIR}/generated/breakup_version.hpp)
add_custom_target(breakup_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${breakup_version_header}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${breakup_version_header}
  COMMENT "Stamping the code version")
add_dependencies(breakup_campaign breakup_version)
target_include_directories(breakup_campaign PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(breakup main.cpp)
target_link_libraries(breakup PRIVATE breakup::campaign breakup_warnings breakup_fp)
