# display: resolving sub-pixels to pixels, presenters (PNG, poster, window), the command-line front end.
add_library(tessera_display STATIC
  cli/args.cpp
  local_job.cpp
  local_renderer.cpp
  partition_assignment.cpp
  wall_job.cpp
  pixel_accumulator.cpp
  tile_window.cpp
  window_presenter.cpp
)
target_link_libraries(tessera_display PUBLIC tessera_compute tessera_wallconfig tessera_common
                      PRIVATE tessera_warnings)
# The window presenter (tile_window.cpp); Debian's SDL2 CMake config provides the SDL2::SDL2 target.
target_link_libraries(tessera_display PRIVATE SDL2::SDL2)

add_executable(tessera
  cli/cmd_compare.cpp
  cli/cmd_generate.cpp
  cli/cmd_info.cpp
  cli/main.cpp
  cli/cmd_render.cpp
  cli/wall_render.cpp
  cli/scene_setup.cpp
  cli/cmd_reference.cpp
)
target_link_libraries(tessera PRIVATE tessera_display tessera_warnings)
