find_package(GTest REQUIRED)
include(GoogleTest)

# main() for every test: the executables' process settings, then the tests.
add_library(higs_test_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
target_link_libraries(higs_test_main PUBLIC higs_core GTest::gtest)
higs_target_defaults(higs_test_main)

# One test executable per test file: tests/<lib>/<name>_test.cpp -> test_<lib>_<name>.
file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${test_sources})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  get_filename_component(dir ${rel} DIRECTORY)
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${name})
  set(target test_${dir}_${name})
  higs_add_executable(${target} ${src})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE higs_cli higs_test_main GTest::gtest)
  target_compile_definitions(${target} PRIVATE
    HIGS_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    HIGS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120)
endforeach()
