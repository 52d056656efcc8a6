# display: resolving sub-pixels to pixels, presenters (PNG, poster, window), the command-line front end.
add_library(tessera_display STATIC
  cli/args.cpp
  local_renderer.cpp
  pixel_accumulator.cpp
)
target_link_libraries(tessera_display PUBLIC tessera_compute tessera_wallconfig tessera_common
                      PRIVATE tessera_warnings)

add_executable(tessera
  cli/cmd_compare.cpp
  cli/cmd_generate.cpp
  cli/cmd_info.cpp
  cli/main.cpp
  cli/cmd_render.cpp
  cli/scene_setup.cpp
  cli/cmd_reference.cpp
)
target_link_libraries(tessera PRIVATE tessera_display tessera_warnings)
