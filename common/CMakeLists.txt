# common: what every rank needs. Depends on nothing of ours.
#   base/      errors and checks, the counter-based RNG, JSON input
#   model/     mesh, camera, colour, transfer function, images, the sub-pixel buffer
#   io/        dataset resolution, readers and writers (io/detail/: the one array decoder)
#   protocol/  wire format and the messages of the frame protocol
#   comm/      the communicator interface and the in-process group
#   datasets/  the synthetic airflow dataset
#   scene/     the one set of rules that turns options and data into a scene
#   mpi/       the Communicator over MPI: tessera_mpi, the only target that links MPI
add_library(tessera_common STATIC
  base/chunk_pool.cpp
  base/error.cpp
  base/json_input.cpp
  comm/communicator.cpp
  comm/local_communicator.cpp
  comm/local_job.cpp
  datasets/airflow.cpp
  io/cell_range.cpp
  io/dataset.cpp
  io/detail/array_cursor.cpp
  io/detail/compressor.cpp
  io/png_stream.cpp
  io/png_strip_writer.cpp
  io/reader_support.cpp
  io/vtk_legacy_reader.cpp
  io/vtm_reader.cpp
  io/vtu_reader.cpp
  io/vtu_writer.cpp
  io/xml_tokenizer.cpp
  model/camera.cpp
  model/camera_path.cpp
  model/color_space.cpp
  model/image.cpp
  model/mesh.cpp
  model/subpixel_buffer.cpp
  model/transfer_function.cpp
  protocol/control_messages.cpp
  protocol/frame_spec.cpp
  protocol/tile_runs.cpp
  scene/scene.cpp
)
# The VTK XML readers decompress vtkZLibDataCompressor blocks with libdeflate (faster than zlib for whole
# blocks; zlib still writes them, and the PNGs), vtkLZ4DataCompressor and vtkLZMADataCompressor blocks
# with liblz4 and liblzma (Debian: libdeflate-dev, liblz4-dev, liblzma-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(TESSERA_DEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)
pkg_check_modules(TESSERA_LZ4 REQUIRED IMPORTED_TARGET GLOBAL liblz4)
pkg_check_modules(TESSERA_LZMA REQUIRED IMPORTED_TARGET GLOBAL liblzma)
target_include_directories(tessera_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tessera_common
  PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE tessera_warnings PNG::PNG ZLIB::ZLIB PkgConfig::TESSERA_DEFLATE PkgConfig::TESSERA_LZ4
          PkgConfig::TESSERA_LZMA)

add_library(tessera_mpi STATIC mpi/mpi_communicator.cpp)
target_link_libraries(tessera_mpi PUBLIC tessera_common PRIVATE tessera_warnings MPI::MPI_CXX)
