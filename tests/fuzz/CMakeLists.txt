# libFuzzer targets (docs/ROBUSTNESS.md): one per parser of outside input, built with clang and the
# sanitizers (TESSERA_SANITIZE), every library instrumented for coverage (-fsanitize=fuzzer-no-link, set
# on tessera_warnings in the top-level CMakeLists.txt). run_all.sh runs them for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TESSERA_FUZZ=ON needs clang: configure with CXX=clang++ (Debian: clang, libclang-rt-dev)")
endif()
if(NOT TESSERA_SANITIZE)
  message(FATAL_ERROR "TESSERA_FUZZ=ON needs TESSERA_SANITIZE=ON (fuzzing without ASan and UBSan misses most bugs)")
endif()

# tessera_fuzz(<name> <source> [EXT <extension>] LIBS <lib>...)
function(tessera_fuzz name source)
  cmake_parse_arguments(F "" "EXT" "LIBS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tessera_warnings ${F_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(F_EXT)
    target_compile_definitions(${name} PRIVATE TESSERA_FUZZ_EXT="${F_EXT}")
  endif()
  # Every committed input (seeds and the regression inputs of past findings) once: a finding that
  # comes back fails the test (run_all.sh fuzzes further).
  add_test(NAME ${name}_corpus
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_all.sh $<TARGET_FILE_DIR:${name}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus 0 ${CMAKE_BINARY_DIR}/fuzz-output/replay ${name})
  set_tests_properties(${name}_corpus PROPERTIES TIMEOUT 120 LABELS "unit;fuzz")
endfunction()

tessera_fuzz(fuzz_vtk_legacy fuzz_mesh_reader.cpp EXT ".vtk" LIBS tessera_common)
tessera_fuzz(fuzz_vtu fuzz_mesh_reader.cpp EXT ".vtu" LIBS tessera_common)
tessera_fuzz(fuzz_pvtu fuzz_dataset_index.cpp EXT ".pvtu" LIBS tessera_common)
tessera_fuzz(fuzz_vtm fuzz_dataset_index.cpp EXT ".vtm" LIBS tessera_common)
tessera_fuzz(fuzz_tf_json fuzz_transfer_function.cpp LIBS tessera_common)
tessera_fuzz(fuzz_paraview_colormap fuzz_transfer_function.cpp LIBS tessera_common)
tessera_fuzz(fuzz_camera fuzz_camera.cpp LIBS tessera_common)
tessera_fuzz(fuzz_wall_config fuzz_wall_config.cpp LIBS tessera_wallconfig)
tessera_fuzz(fuzz_png fuzz_png.cpp LIBS tessera_common)
tessera_fuzz(fuzz_frame_spec fuzz_frame_spec.cpp LIBS tessera_common)
tessera_fuzz(fuzz_tile_runs fuzz_tile_runs.cpp LIBS tessera_common)
tessera_fuzz(fuzz_control_messages fuzz_control_messages.cpp LIBS tessera_common)
tessera_fuzz(fuzz_camera_path fuzz_camera_path.cpp LIBS tessera_common)
tessera_fuzz(fuzz_command_line fuzz_command_line.cpp LIBS tessera_control)

# Writes the wire-message seeds (corpus/fuzz_frame_spec/, fuzz_tile_runs/, fuzz_control_messages/) from
# the encoders; run by hand when a message changes: build/bin/make_wire_seeds tests/fuzz/corpus
add_executable(make_wire_seeds make_wire_seeds.cpp)
target_link_libraries(make_wire_seeds PRIVATE tessera_warnings tessera_common)
