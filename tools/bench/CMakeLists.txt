# Benchmarks: one thin main() each over bench_util (timing, medians, the
# --threads / --json options, the CLI's error handling, the JSON writer and
# the optional Open3D TSDF cross-check, open3d_tsdf.py).
add_library(higs_bench_util STATIC)
higs_target_sources(higs_bench_util SOURCES bench_util.cpp)
target_include_directories(higs_bench_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(higs_bench_util PRIVATE HIGS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(higs_bench_util PUBLIC higs_cli)
higs_target_defaults(higs_bench_util)

foreach(name bench_align bench_grounding bench_grounding_free bench_init bench_vl_init bench_mapping bench_mesh_metrics bench_query bench_slam bench_synth bench_tsdf)
  higs_add_executable(${name} SOURCES ${name}.cpp)
  target_link_libraries(${name} PRIVATE higs_bench_util)
endforeach()
