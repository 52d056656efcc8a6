# Unit and integration tests. Each test file is one executable and one CTest test with a timeout.
find_package(Catch2 2 REQUIRED)
add_library(tessera_catch_main OBJECT catch_main.cpp)
target_link_libraries(tessera_catch_main PUBLIC Catch2::Catch2)

# tessera_test(<name> <source>... [LIBS <lib>...] [TIMEOUT <s>] [LABELS <l>...])
function(tessera_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:tessera_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 tessera_warnings ${T_LIBS})
  target_compile_definitions(${name} PRIVATE TESSERA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TESSERA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

tessera_test(error_test common/error_test.cpp LIBS tessera_common)
tessera_test(cell_geometry_test compute/cell_geometry_test.cpp LIBS tessera_compute)
