# wallconfig: the wall model, its JSON parsing and validation, tile and frustum math.
add_library(tessera_wallconfig STATIC
  rank_assignment.cpp
  tile_layout.cpp
  wall_config.cpp
  window_layout.cpp
)
target_link_libraries(tessera_wallconfig PUBLIC tessera_common nlohmann_json::nlohmann_json PRIVATE tessera_warnings)
