# Unit and integration tests. Each test file is one executable and one CTest test with a timeout.
# Catch2 v3 (Debian 13, Ubuntu 24.04) or v2 (Debian 12); tests include it through support/catch.h.
# tessera_catch is what a test links: the framework and a main().
find_package(Catch2 3 QUIET)
if(Catch2_FOUND)
  set(TESSERA_CATCH2_MAJOR 3)
else()
  find_package(Catch2 2 REQUIRED)
  set(TESSERA_CATCH2_MAJOR 2)
endif()
message(STATUS "Tessera tests: Catch2 ${Catch2_VERSION}")
add_library(tessera_catch INTERFACE)
target_compile_definitions(tessera_catch INTERFACE TESSERA_CATCH2_MAJOR=${TESSERA_CATCH2_MAJOR})
target_include_directories(tessera_catch INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
if(TESSERA_CATCH2_MAJOR EQUAL 3)
  target_link_libraries(tessera_catch INTERFACE Catch2::Catch2WithMain)
else()
  # v2 has no main library: ours, as a static library (the linker takes main() from it).
  add_library(tessera_catch_main STATIC support/catch_main.cpp)
  target_link_libraries(tessera_catch_main PUBLIC Catch2::Catch2 PRIVATE tessera_warnings)
  target_compile_definitions(tessera_catch_main PRIVATE TESSERA_CATCH2_MAJOR=2)
  target_include_directories(tessera_catch_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tessera_catch INTERFACE tessera_catch_main)
endif()

# tessera_test(<name> <source>... [LIBS <lib>...] [TIMEOUT <s>] [LABELS <l>...])
# Every such test is labelled `unit`: the sanitizer build runs `ctest -L unit -LE slow` (./tessera
# sanitize), so a test too slow under ASan + UBSan for CI's budget says so with the label `slow`.
function(tessera_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE tessera_catch tessera_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TESSERA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  set_tests_properties(${name} PROPERTIES LABELS "unit;${T_LABELS}")
endfunction()

tessera_test(error_test common/base/error_test.cpp LIBS tessera_common)
tessera_test(vtk_legacy_reader_test common/io/vtk_legacy_reader_test.cpp LIBS tessera_common ZLIB::ZLIB)
tessera_test(vtu_reader_test common/io/vtu_reader_test.cpp LIBS tessera_common ZLIB::ZLIB)
tessera_test(dataset_test common/io/dataset_test.cpp LIBS tessera_common ZLIB::ZLIB)
tessera_test(cell_range_test common/io/cell_range_test.cpp LIBS tessera_common ZLIB::ZLIB TIMEOUT 300)
# Files written by VTK's own writers (tests/data/vtk_written/) against the project's format; renders.
tessera_test(vtk_written_test common/io/vtk_written_test.cpp LIBS tessera_display TIMEOUT 120)
tessera_test(transfer_function_test common/model/transfer_function_test.cpp LIBS tessera_common)
tessera_test(image_test common/model/image_test.cpp LIBS tessera_common PNG::PNG)
tessera_test(camera_test common/model/camera_test.cpp LIBS tessera_common)
tessera_test(camera_path_test common/model/camera_path_test.cpp LIBS tessera_common)
tessera_test(subpixel_buffer_test common/model/subpixel_buffer_test.cpp LIBS tessera_common)
tessera_test(scene_test common/scene/scene_test.cpp LIBS tessera_common)
tessera_test(png_stream_test common/io/png_stream_test.cpp LIBS tessera_common)
tessera_test(png_strip_writer_test common/io/png_strip_writer_test.cpp LIBS tessera_common TIMEOUT 180 LABELS slow)
tessera_test(cell_geometry_test compute/model/cell_geometry_test.cpp LIBS tessera_compute)
tessera_test(point_locator_test compute/reference/point_locator_test.cpp LIBS tessera_compute)
tessera_test(reference_raycaster_test compute/reference/reference_raycaster_test.cpp LIBS tessera_compute)
tessera_test(counter_rng_test common/base/counter_rng_test.cpp LIBS tessera_common)
tessera_test(density_test compute/model/density_test.cpp LIBS tessera_compute)
tessera_test(view_density_test compute/model/view_density_test.cpp LIBS tessera_compute)
tessera_test(tet_integral_test compute/model/tet_integral_test.cpp LIBS tessera_compute)
tessera_test(poisson_test compute/model/poisson_test.cpp LIBS tessera_compute)
tessera_test(particle_count_test compute/model/particle_count_test.cpp LIBS tessera_compute)
# Midpoint references of random cells: about 10 s here, over 120 s under the sanitizers.
tessera_test(adaptive_count_test compute/model/adaptive_count_test.cpp LIBS tessera_compute TIMEOUT 300)
tessera_test(line_integral_test compute/model/line_integral_test.cpp LIBS tessera_compute)
# Brute-force reference quadrature of many cells: about 80 s alone under the sanitizers.
tessera_test(cell_summary_test compute/model/cell_summary_test.cpp LIBS tessera_compute TIMEOUT 300)
tessera_test(particle_generator_test compute/sampling/particle_generator_test.cpp LIBS tessera_compute LABELS slow)
tessera_test(frame_plan_test compute/sampling/frame_plan_test.cpp LIBS tessera_compute)
tessera_test(vtu_writer_test common/io/vtu_writer_test.cpp LIBS tessera_common ZLIB::ZLIB)
tessera_test(airflow_test common/datasets/airflow_test.cpp LIBS tessera_common tessera_compute)
tessera_test(fluctuation_test properties/fluctuation_test.cpp LIBS tessera_display TIMEOUT 300)
tessera_test(wall_config_test wallconfig/wall_config_test.cpp LIBS tessera_wallconfig)
tessera_test(tile_layout_test wallconfig/tile_layout_test.cpp LIBS tessera_wallconfig)
tessera_test(rank_assignment_test wallconfig/rank_assignment_test.cpp LIBS tessera_wallconfig)
tessera_test(window_layout_test wallconfig/window_layout_test.cpp LIBS tessera_wallconfig)

# Communicator: the in-process group (Catch, one thread per rank) and the MPI wiring (plain programs run
# under mpirun; every rank prints what failed and exits non-zero).
tessera_test(local_communicator_test common/comm/local_communicator_test.cpp LIBS tessera_common Threads::Threads)
set(TESSERA_MPI_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
add_executable(mpi_communicator_test mpi/mpi_communicator_test.cpp)
target_link_libraries(mpi_communicator_test PRIVATE tessera_mpi tessera_warnings MPI::MPI_CXX)
foreach(np 3 4)
  add_test(NAME mpi_communicator_test_np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -np ${np} $<TARGET_FILE:mpi_communicator_test> ${np})
  set_tests_properties(mpi_communicator_test_np${np} PROPERTIES TIMEOUT 60 LABELS mpi
                       ENVIRONMENT "${TESSERA_MPI_TEST_ENV}")
endforeach()
# One rank ends the job (abort, or death by SIGKILL) while the others block in receive: the whole job
# must end within 30 s with a non-zero status (expect_job_end.sh checks both and prints the time).
add_executable(mpi_abort_test mpi/mpi_abort_test.cpp)
target_link_libraries(mpi_abort_test PRIVATE tessera_mpi tessera_warnings)
# abort(3) must end the job with status 3; a SIGKILLed rank with any non-zero status.
foreach(mode_status abort:3 kill:nonzero)
  string(REPLACE ":" ";" mode_status ${mode_status})
  list(GET mode_status 0 mode)
  list(GET mode_status 1 status)
  add_test(NAME mpi_${mode}_ends_all_ranks
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi/expect_job_end.sh 30 ${status}
                   ${MPIEXEC_EXECUTABLE} --oversubscribe -np 3 $<TARGET_FILE:mpi_abort_test> ${mode})
  set_tests_properties(mpi_${mode}_ends_all_ranks PROPERTIES TIMEOUT 45 LABELS mpi
                       ENVIRONMENT "${TESSERA_MPI_TEST_ENV}")
endforeach()
tessera_test(frame_spec_test common/protocol/frame_spec_test.cpp LIBS tessera_common)
tessera_test(tile_runs_test common/protocol/tile_runs_test.cpp LIBS tessera_common)
tessera_test(control_messages_test common/protocol/control_messages_test.cpp LIBS tessera_common)
tessera_test(convergence_test properties/convergence_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(determinism_test properties/determinism_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(stiff_cases_test properties/stiff_cases_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(fine_mesh_test properties/fine_mesh_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(narrow_spike_test properties/narrow_spike_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(near_eye_test properties/near_eye_test.cpp LIBS tessera_display TIMEOUT 300 LABELS slow)
tessera_test(plan_reuse_test properties/plan_reuse_test.cpp LIBS tessera_display TIMEOUT 300)

# Benchmark (not a test, not registered with CTest): generation vs projection throughput, docs/BENCHMARKS.md.
add_executable(projection_probe bench/projection_probe.cpp)
target_link_libraries(projection_probe PRIVATE tessera_compute tessera_warnings)
target_compile_definitions(projection_probe PRIVATE TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(projection_probe PRIVATE -g)  # instruction counts by source line
add_executable(pbvr_bench bench/pbvr_bench.cpp)
target_link_libraries(pbvr_bench PRIVATE tessera_cli tessera_warnings)
# The full count of hexahedra against midpoint references on random distorted cells (not a test).
add_executable(count_accuracy bench/count_accuracy.cpp)
target_link_libraries(count_accuracy PRIVATE tessera_compute tessera_warnings)
target_include_directories(count_accuracy PRIVATE ${PROJECT_SOURCE_DIR})
# The bare-loop limit of generation and of projection + depth test on one core (not a test).
add_executable(bare_loop bench/bare_loop.cpp)
target_link_libraries(bare_loop PRIVATE tessera_common tessera_warnings)
tessera_test(wall_job_test display/wall_job_test.cpp LIBS tessera_display TIMEOUT 300)

# The window presenter, checked on a real X screen: run under Xvfb (no GPU, no window manager, so
# window positions are exact); the test reads the root window back with XGetImage (libX11). -noreset:
# Xvfb otherwise resets whenever its last client disconnects, refusing the next test case's connection.
find_package(X11 REQUIRED)
add_executable(tile_window_test display/presenters/window/tile_window_test.cpp)
target_link_libraries(tile_window_test PRIVATE tessera_catch tessera_warnings tessera_window SDL2::SDL2 X11::X11)
target_include_directories(tile_window_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(tile_window_test PRIVATE TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                    TESSERA_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_test(NAME tile_window_test
         COMMAND xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" $<TARGET_FILE:tile_window_test>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(tile_window_test PROPERTIES TIMEOUT 60 LABELS window ENVIRONMENT "SDL_VIDEODRIVER=x11")

add_executable(control_window_test display/presenters/window/control_window_test.cpp)
target_link_libraries(control_window_test PRIVATE tessera_catch tessera_warnings tessera_window SDL2::SDL2 X11::X11)
target_include_directories(control_window_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME control_window_test
         COMMAND xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" $<TARGET_FILE:control_window_test>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(control_window_test PROPERTIES TIMEOUT 60 LABELS window ENVIRONMENT "SDL_VIDEODRIVER=x11")

add_executable(wall_windows_test display/wall_windows_test.cpp)
target_link_libraries(wall_windows_test PRIVATE tessera_catch tessera_warnings tessera_window X11::X11)
target_include_directories(wall_windows_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_compile_definitions(wall_windows_test PRIVATE TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     TESSERA_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_test(NAME wall_windows_test
         COMMAND xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" $<TARGET_FILE:wall_windows_test>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(wall_windows_test PROPERTIES TIMEOUT 120 LABELS window ENVIRONMENT "SDL_VIDEODRIVER=x11")

# Whole-program MPI tests of the wall pipeline (scripts driving mpirun).
# wall_tcp: the job as between hosts (TCP only, hostfile, rankfile, appfile with a DISPLAY per display
# rank; docs/DEPLOY.md).
foreach(script wall_poster_identity wall_failures wall_orbit wall_tcp)
  add_test(NAME ${script} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/${script}.sh $<TARGET_FILE:tessera>
                                  ${CMAKE_BINARY_DIR}/test-output/${script})
  set_tests_properties(${script} PROPERTIES TIMEOUT 300 LABELS mpi RUN_SERIAL TRUE)
endforeach()
tessera_test(tile_router_test compute/projection/tile_router_test.cpp LIBS tessera_compute)
tessera_test(particle_pipeline_test compute/work/particle_pipeline_test.cpp LIBS tessera_compute)
tessera_test(frame_source_test display/frame_source_test.cpp LIBS tessera_display)
tessera_test(pixel_accumulator_test display/compositing/pixel_accumulator_test.cpp LIBS tessera_display)
tessera_test(direct_send_test display/compositing/direct_send_test.cpp LIBS tessera_display)

# Frame lock, measured: a camera path played on the 2x2 wall with windows under Xvfb and mpirun.
add_test(NAME wall_play_windows COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/wall_play_windows.sh $<TARGET_FILE:tessera>
                                        ${CMAKE_BINARY_DIR}/test-output/wall_play_windows ${PROJECT_SOURCE_DIR})
set_tests_properties(wall_play_windows PROPERTIES TIMEOUT 300 LABELS "mpi;window" RUN_SERIAL TRUE)

# The command line's exit codes and messages.
add_test(NAME cli_exit_codes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/exit_codes.sh $<TARGET_FILE:tessera>
                                     ${CMAKE_BINARY_DIR}/test-output/cli_exit_codes ${PROJECT_SOURCE_DIR}/tests/data)
set_tests_properties(cli_exit_codes PROPERTIES TIMEOUT 120 LABELS unit)
# Every invalid scene option and dataset: the same status and message on every path (one process, the
# wall in one process, the wall under mpirun).
add_test(NAME scene_parity COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/scene_parity.sh $<TARGET_FILE:tessera>
                                   ${CMAKE_BINARY_DIR}/test-output/scene_parity)
set_tests_properties(scene_parity PROPERTIES TIMEOUT 300 LABELS mpi RUN_SERIAL TRUE)
# The live service: every command against `tessera serve`, in one process and under mpirun.
find_program(TESSERA_PYTHON3 python3 REQUIRED)
add_test(NAME serve_commands COMMAND ${TESSERA_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/app/serve_commands.py
                                     $<TARGET_FILE:tessera> ${CMAKE_BINARY_DIR}/test-output/serve_commands
                                     ${PROJECT_SOURCE_DIR})
set_tests_properties(serve_commands PROPERTIES TIMEOUT 300 LABELS mpi RUN_SERIAL TRUE)
tessera_test(work_assignment_test compute/work/work_assignment_test.cpp LIBS tessera_display)
tessera_test(command_test display/control/command_test.cpp LIBS tessera_control)
tessera_test(command_server_test display/control/command_server_test.cpp LIBS tessera_control TIMEOUT 60)
tessera_test(control_options_test display/control/control_options_test.cpp LIBS tessera_control)
# `tessera bench` end to end: the sweep's CSV and plots, the cached reference, the error estimate against
# the measured error, the wall sweep, bad options (runs the binary, so it depends on it).
tessera_test(bench_test app/bench_test.cpp LIBS tessera_common PNG::PNG TIMEOUT 180 LABELS slow)
add_dependencies(bench_test tessera)
tessera_test(bench_estimate_test app/bench_estimate_test.cpp LIBS tessera_common PNG::PNG TIMEOUT 180 LABELS slow)
add_dependencies(bench_estimate_test tessera)
# `tessera bench --wall` under mpirun: the same errors as in one process, the cached reference, bad options.
add_test(NAME bench_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/bench_mpi.sh $<TARGET_FILE:tessera>
                                ${CMAKE_BINARY_DIR}/test-output/bench_mpi)
set_tests_properties(bench_mpi PROPERTIES TIMEOUT 180 LABELS mpi RUN_SERIAL TRUE)

# The libFuzzer targets (clang, with the sanitizers): docs/ROBUSTNESS.md.
if(TESSERA_FUZZ)
  add_subdirectory(fuzz)
endif()

# The launcher: usage text, and the packages it picks for each release (fake os-release files).
add_test(NAME launcher COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/launcher_test.sh ${PROJECT_SOURCE_DIR}
                               ${CMAKE_BINARY_DIR}/test-output/launcher)
set_tests_properties(launcher PROPERTIES TIMEOUT 60)
