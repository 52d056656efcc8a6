# display: compositing, resolving and presenting, the master's frame loop, and the command line.
#   compositing/        sub-pixels from compute ranks to pixels (the direct-send strategy, the accumulator)
#   presenters/         where tiles are shown; presenters/window/ is tessera_window, the only SDL target
#   control/            the command channel (tessera_control: the line protocol over TCP; no SDL, no MPI)
#   live/               the live service's frames (progressive refinement, camera control)
#   app/                the tessera executable (its own CMakeLists)
add_library(tessera_display STATIC
  clamp_warning.cpp
  compositing/direct_send.cpp
  compositing/pixel_accumulator.cpp
  display_rank.cpp
  frame_source.cpp
  live/camera_control.cpp
  live/live_frames.cpp
  live/path_frames.cpp
  local_renderer.cpp
  master.cpp
  presenters/poster.cpp
  presenters/preview.cpp
  stats_csv.cpp
  wall_job.cpp
)
target_link_libraries(tessera_display PUBLIC tessera_compute tessera_wallconfig tessera_common tessera_control
                      PRIVATE tessera_warnings)

add_library(tessera_control STATIC
  control/command.cpp
  control/command_server.cpp
  control/control_options.cpp
)
target_link_libraries(tessera_control PUBLIC tessera_common Threads::Threads PRIVATE tessera_warnings)

# Debian's SDL2 and SDL2_ttf CMake configs provide the SDL2::SDL2 and SDL2_ttf::SDL2_ttf targets.
add_library(tessera_window STATIC
  presenters/window/control_window.cpp
  presenters/window/tile_window.cpp
  presenters/window/window_presenter.cpp
)
target_link_libraries(tessera_window PUBLIC tessera_display PRIVATE tessera_warnings SDL2::SDL2 SDL2_ttf::SDL2_ttf)

add_subdirectory(app)
