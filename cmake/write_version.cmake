# Run at build time (cmake -P): writes OUTPUT, a header defining BREAKUP_VERSION as
# "<VERSION>+<commit>" (with "-dirty" when tracked files differ from the commit), so that every result
# names the code it came from even when the build directory outlives several commits. The file is rewritten
# only when the text changes: an unchanged commit recompiles nothing.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
if(failed OR NOT commit)
  set(commit "unknown")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SOURCE_DIR}
                  OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(changes)
    string(APPEND commit "-dirty")
  endif()
endif()
file(CONFIGURE OUTPUT ${OUTPUT} CONTENT "#pragma once\n#define BREAKUP_VERSION \"${VERSION}+${commit}\"\n")
