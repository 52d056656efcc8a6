# compute: the particle model (density, per-cell counts, samplers), projection, the reference ray caster.
add_library(tessera_compute STATIC
  cell_sampler.cpp
  optical_depth_table.cpp
  particle_count.cpp
  particle_generator.cpp
  projector.cpp
  tet_integral.cpp
  tile_router.cpp
  cell_geometry.cpp
  point_locator.cpp
  reference_raycaster.cpp
)
target_link_libraries(tessera_compute PUBLIC tessera_common tessera_wallconfig Threads::Threads PRIVATE tessera_warnings)
