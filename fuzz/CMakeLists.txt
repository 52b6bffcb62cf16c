# The libFuzzer targets: one executable per fuzz/NAME_fuzz.cpp (a new file is a new target).
# Configured by MOCARC_FUZZ=ON with clang; see docs/fuzzing.md and scripts/fuzz.sh.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)

add_library(mocarc_fuzz_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_support.cpp)
target_include_directories(mocarc_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(mocarc_fuzz_support PUBLIC mocarc_io mocarc_codec)
target_compile_definitions(mocarc_fuzz_support PUBLIC
                           MOCARC_FUZZ_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

add_custom_target(fuzz)
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  # A target that needs more than io and codec names its libraries on a line of its own:
  #   // fuzz-libraries: mocarc_server
  file(STRINGS ${source} library_line REGEX "^// fuzz-libraries:")
  string(REPLACE "// fuzz-libraries:" "" libraries "${library_line}")
  separate_arguments(libraries)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE mocarc_fuzz_support ${libraries})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz ${name})
endforeach()
