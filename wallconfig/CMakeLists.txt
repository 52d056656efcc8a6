# wallconfig: the wall model, its JSON parsing and validation, tile and frustum math.
add_library(tessera_wallconfig STATIC
)
target_link_libraries(tessera_wallconfig PUBLIC tessera_common PRIVATE tessera_warnings)
