# breakup::campaign: the command line, the campaign driver and its worker processes.
# OpenMPI's C API for the MPI backend (campaign/mpi_backend.cpp); no other module links MPI.
find_package(MPI REQUIRED COMPONENTS C)
breakup_module(campaign DEPS breakup::io Boost::program_options Boost::filesystem Threads::Threads MPI::MPI_C)

# The version stored with every result: project version plus the commit the build came from.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE breakup_git_commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT breakup_git_commit)
  set(breakup_git_commit "unknown")
endif()
set_property(SOURCE cli.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             BREAKUP_VERSION="${PROJECT_VERSION}+${breakup_git_commit}")

add_executable(breakup main.cpp)
target_link_libraries(breakup PRIVATE breakup::campaign breakup_warnings breakup_fp)
