# libFuzzer targets for the readers of outside files (issue 23): the case reader, the campaign reader, the
# atmosphere CSV reader and the mesh loader. Built by the `fuzz` preset (Debian's clang,
# -fsanitize=fuzzer-no-link,address on every target, -fsanitize=fuzzer on these); run by scripts/fuzz with
# seed corpora from configs/ and tests/fuzz/corpus/.
#
# Debian 12's clang 14 cannot compile engine/collision.cpp (lambdas capturing structured bindings, C++20
# P1091, clang >= 16), which the readers never call: the fuzzers link their own copy of the engine, io and
# samplers libraries built from the same sources without it.
file(GLOB fuzz_engine_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/*.cpp)
list(FILTER fuzz_engine_sources EXCLUDE REGEX "/engine/collision\\.cpp$")
file(GLOB fuzz_io_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/io/*.cpp)
file(GLOB fuzz_samplers_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/samplers/*.cpp)
add_library(breakup_fuzz_readers STATIC ${fuzz_engine_sources} ${fuzz_io_sources} ${fuzz_samplers_sources})
target_include_directories(breakup_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR})
# The dependencies of engine/, io/ and samplers/ (their CMakeLists.txt).
target_link_libraries(breakup_fuzz_readers PUBLIC Eigen3::Eigen embree ${GeographicLib_LIBRARIES}
                                                  tomlplusplus::tomlplusplus assimp::assimp hdf5::hdf5)
target_link_libraries(breakup_fuzz_readers PRIVATE breakup_warnings breakup_fp)

foreach(name case_reader campaign_reader atmosphere_csv mesh_loader)
  add_executable(fuzz_${name} ${name}_fuzzer.cpp)
  target_link_libraries(fuzz_${name} PRIVATE breakup_fuzz_readers breakup_warnings breakup_fp)
  target_compile_definitions(fuzz_${name} PRIVATE BREAKUP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
