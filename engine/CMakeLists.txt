# engine: run configuration, the trainer loop and the `bsac` program. Depends on every room.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/engine/version.h @ONLY)

add_library(engine STATIC
  cli.cc
)
target_include_directories(engine PUBLIC ${PROJECT_SOURCE_DIR}
                                  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(engine PUBLIC vecenv PRIVATE CLI11::CLI11 fmt::fmt)
bsac_target_options(engine)

add_executable(bsac main.cc)
target_link_libraries(bsac PRIVATE engine)
bsac_target_options(bsac)
