# Writes OUT from the template IN with HIGS_GIT_HASH = the short hash of the
# checkout in SRC (plus "-dirty" when tracked files differ from it) and
# PROJECT_VERSION = VERSION. Run at every build (cmake -P), so the stamp in
# weight sidecars and map files follows new commits without a re-configure;
# configure_file leaves OUT untouched when nothing changed, so nothing
# recompiles then.
execute_process(COMMAND git rev-parse --short HEAD
  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE HIGS_GIT_HASH
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT HIGS_GIT_HASH)
  set(HIGS_GIT_HASH "unknown")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no
    WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE changes
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(changes)
    string(APPEND HIGS_GIT_HASH "-dirty")
  endif()
endif()
set(PROJECT_VERSION ${VERSION})
configure_file(${IN} ${OUT} @ONLY)
