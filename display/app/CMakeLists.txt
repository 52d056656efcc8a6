# The tessera executable: main, one file per command, the option parser. tessera_cli holds what the
# commands share, so tests can link it.
add_library(tessera_cli STATIC
  args.cpp
  bench.cpp
  bench_model.cpp
  cache_options.cpp
  frame_options.cpp
  gnuplot.cpp
  scene_options.cpp
  wall_render.cpp
)
target_link_libraries(tessera_cli PUBLIC tessera_display tessera_window tessera_mpi PRIVATE tessera_warnings)

add_executable(tessera
  cmd_bench.cpp
  cmd_compare.cpp
  cmd_generate.cpp
  cmd_info.cpp
  cmd_play.cpp
  cmd_reference.cpp
  cmd_render.cpp
  cmd_serve.cpp
  main.cpp
)
target_link_libraries(tessera PRIVATE tessera_cli tessera_warnings)
