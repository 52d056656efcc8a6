# common: data model, math, transfer functions, readers and writers, image I/O, errors, timing.
# Depends on nothing of ours.
add_library(tessera_common STATIC
  airflow.cpp
  array_cursor.cpp
  camera.cpp
  cell_range.cpp
  color_space.cpp
  control_messages.cpp
  dataset.cpp
  error.cpp
  frame_spec.cpp
  image.cpp
  json_input.cpp
  local_communicator.cpp
  mesh.cpp
  mpi_communicator.cpp
  png_strip_writer.cpp
  reader_support.cpp
  subpixel_buffer.cpp
  tile_runs.cpp
  transfer_function.cpp
  vtk_legacy_reader.cpp
  vtu_reader.cpp
  vtu_writer.cpp
  xml_tokenizer.cpp
)
target_include_directories(tessera_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tessera_common
  PUBLIC glm::glm nlohmann_json::nlohmann_json MPI::MPI_CXX
  PRIVATE tessera_warnings PNG::PNG ZLIB::ZLIB)
