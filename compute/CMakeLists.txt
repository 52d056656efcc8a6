# compute: the particle model and everything a compute rank does.
#   model/       density (eqs. 4-7), optical depth, counts (eqs. 8-9), cell geometry
#   sampling/    per-cell plans and samplers
#   projection/  projection to canvas sub-pixels, routing by tile
#   reference/   the reference ray caster (ground truth)
#   work/        work assignment (files and cell ranges to ranks), the threaded particle pipeline
#   compute_rank the compute role of the wall: load once, then one call per frame
add_library(tessera_compute STATIC
  compute_rank.cpp
  model/cell_geometry.cpp
  model/cell_map.cpp
  model/cell_subdivision.cpp
  model/adaptive_count.cpp
  model/cell_summary.cpp
  model/optical_depth_table.cpp
  model/particle_count.cpp
  model/poisson.cpp
  model/tau_pieces.cpp
  model/tau_polynomial.cpp
  model/tet_integral.cpp
  model/view_density.cpp
  projection/tile_router.cpp
  work/particle_pipeline.cpp
  reference/point_locator.cpp
  reference/reference_raycaster.cpp
  sampling/cell_sampler.cpp
  sampling/particle_generator.cpp
  sampling/plan_cache.cpp
  sampling/tet_slice_sampler.cpp
  work/work_assignment.cpp
)
target_link_libraries(tessera_compute PUBLIC tessera_common tessera_wallconfig Threads::Threads PRIVATE tessera_warnings)
