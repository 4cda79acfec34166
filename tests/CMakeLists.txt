find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

# Fixtures and slow reference oracles shared by the suites.
file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(breakup_test_support STATIC ${support_sources})
target_include_directories(breakup_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(breakup_test_support PRIVATE BREAKUP_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(breakup_test_support PUBLIC breakup::engine GTest::gtest PRIVATE breakup_warnings breakup_fp)

add_subdirectory(engine)
add_subdirectory(samplers)
add_subdirectory(io)
add_subdirectory(statistics)
add_subdirectory(campaign)

if(BREAKUP_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Every tracked C++ source is clang-formatted (the repository's .clang-format): the style rule of the brief,
# checked by the same test run as everything else.
find_program(CLANG_FORMAT clang-format REQUIRED)
add_test(NAME SourceFormat.EveryTrackedSourceIsClangFormatted
         COMMAND sh -c "git ls-files '*.cpp' '*.hpp' | xargs ${CLANG_FORMAT} --dry-run -Werror"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
