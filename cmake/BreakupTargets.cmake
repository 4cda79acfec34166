# Compiler flags for our own targets only: third-party headers come in as SYSTEM includes.
# (-Wnull-dereference is left out: g++ 12 reports false positives inside libstdc++ once optimising.)
add_library(breakup_warnings INTERFACE)
target_compile_options(breakup_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough -Werror)
# GCC's manual (Instrumentation Options) warns that sanitizers raise the rate of false -Wmaybe-uninitialized
# reports and advises against -Werror with them: g++ 12 flags std::regex's own internals under ASan.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(breakup_warnings INTERFACE -Wno-error=maybe-uninitialized)
endif()
# The fuzz preset builds with clang, whose warnings differ from g++'s (the gate is the g++ build): shown, not
# fatal.
if(BREAKUP_BUILD_FUZZERS)
  target_compile_options(breakup_warnings INTERFACE -Wno-error)
endif()

# Bitwise-reproducible floating point: no fused multiply-add contraction, no fast-math, no -march=native.
add_library(breakup_fp INTERFACE)
target_compile_options(breakup_fp INTERFACE -ffp-contract=off -fno-fast-math)

# breakup_module(<name> DEPS <targets...>): one folder = one static library = one namespace.
# Sources are every .cpp in the folder except main.cpp.
function(breakup_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/main\\.cpp$")
  if(sources)
    add_library(breakup_${name} STATIC ${sources})
    target_include_directories(breakup_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(breakup_${name} PUBLIC ${ARG_DEPS} PRIVATE breakup_warnings breakup_fp)
  else()  # header-only while a module is young
    add_library(breakup_${name} INTERFACE)
    target_include_directories(breakup_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(breakup_${name} INTERFACE ${ARG_DEPS})
  endif()
  add_library(breakup::${name} ALIAS breakup_${name})
endfunction()

# breakup_test_folder(<module> [USES_CLI] [DEPS ...] [SLOW <test> ...]): every tests/<module>/*_test.cpp
# becomes one GoogleTest executable.
function(breakup_test_folder module)
  cmake_parse_arguments(ARG "USES_CLI" "" "DEPS;SLOW" ${ARGN})
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  foreach(test_source ${tests})
    get_filename_component(test_name ${test_source} NAME_WE)
    set(target ${module}_${test_name})
    add_executable(${target} ${test_source})
    target_link_libraries(${target} PRIVATE breakup::${module} ${ARG_DEPS} breakup_test_support
                                            GTest::gtest_main breakup_warnings breakup_fp)
    # Only suites that drive the command line depend on (and wait for) the `breakup` executable. One variable
    # each: a ';'-separated ENVIRONMENT list would be split into separate properties by gtest_discover_tests.
    # SLOW names suites labelled `slow` (the asan test preset leaves them out).
    if(ARG_USES_CLI)
      gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "BREAKUP_BINARY=$<TARGET_FILE:breakup>")
    elseif(test_name IN_LIST ARG_SLOW)
      gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow)
    else()
      gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60)
    endif()
  endforeach()
endfunction()
