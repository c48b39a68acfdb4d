# Benchmarks: one thin main() each over bench_util (timing, medians, the
# table + JSON writer, the CLI's error handling and --threads).
foreach(name bench_init bench_mapping bench_mesh_metrics bench_query bench_synth bench_tsdf)
  higs_add_executable(${name} SOURCES ${name}.cpp)
  target_link_libraries(${name} PRIVATE higs_cli)
endforeach()
