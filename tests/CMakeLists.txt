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

# The campaign report renders in a browser (issue 22, item 4): headless Chromium loads index.html of a 6-run
# report, every image loads and decodes at its file's size, no figure and not the page is blank
# (tests/report/render_report.py). Skipped, with the reason, when Debian's `chromium` is not installed
# (scripts/install-deps installs it). Label `render`: `ctest -L render` runs it alone.
add_test(NAME Report.RendersInHeadlessChromium
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report/render_report.py
                 --breakup $<TARGET_FILE:breakup> --source ${PROJECT_SOURCE_DIR})
set_tests_properties(Report.RendersInHeadlessChromium PROPERTIES LABELS render SKIP_RETURN_CODE 77 TIMEOUT 900)
