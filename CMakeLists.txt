cmake_minimum_required(VERSION 3.25)
project(mocarc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")

option(MOCARC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MOCARC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MOCARC_FUZZ "Build the libFuzzer targets of fuzz/ (clang; ASan and UBSan; asserts on)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MOCARC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MOCARC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MOCARC_FUZZ needs clang (CXX=clang++-14) and libclang-rt-14-dev")
  endif()
  # Asserts stay on: a fuzzer that reaches one has found an input the readers let through.
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency comes from a Debian 12 package (scripts/setup.sh installs them).
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
# The HTTP server: Boost.Beast on Boost.Asio (header-only), OpenSSL for TLS and token digests,
# zlib and brotli for compressed answers.
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(BROTLI REQUIRED IMPORTED_TARGET libbrotlienc libbrotlidec)
# The PostgreSQL backend: libpq's headers at build time, the library loaded on the first
# connection (src/store/libpq_library.h).
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
add_library(mocarc_libpq_headers INTERFACE)
target_include_directories(mocarc_libpq_headers INTERFACE ${LIBPQ_INCLUDE_DIRS})

# One library per module; links point one way:
# cli -> server -> service -> {store, search -> codec, io} -> {motion, math} -> core.
function(mocarc_module name)
  cmake_parse_arguments(M "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  # Rooms of a module (src/io/text/) belong to its library.
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "_test\\.cpp$")
  if(NOT sources)  # a module whose first source is not written yet
    file(WRITE ${PROJECT_BINARY_DIR}/empty_${name}.cpp "")
    set(sources ${PROJECT_BINARY_DIR}/empty_${name}.cpp)
  endif()
  add_library(mocarc_${name} STATIC ${sources} ${M_EXTRA_SOURCES})
  target_include_directories(mocarc_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(mocarc_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
endfunction()

mocarc_module(core DEPS Eigen3::Eigen PRIVATE_DEPS PkgConfig::XXHASH)
mocarc_module(math DEPS mocarc_core)
mocarc_module(motion DEPS mocarc_core)
mocarc_module(io DEPS mocarc_motion)
mocarc_module(codec DEPS mocarc_motion mocarc_math PRIVATE_DEPS PkgConfig::ZSTD)
mocarc_module(search DEPS mocarc_motion mocarc_codec)  # codec: its zstd stage

# The schema's numbered SQL files become a generated source of the store module.
file(GLOB schema_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/*/*.sql)
set(schema_cpp ${PROJECT_BINARY_DIR}/generated/schema_migrations.cpp)
add_custom_command(
  OUTPUT ${schema_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${schema_cpp} -DSCHEMA_DIR=${PROJECT_SOURCE_DIR}/schema
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_schema.cmake
  DEPENDS ${schema_files} ${PROJECT_SOURCE_DIR}/cmake/embed_schema.cmake
  COMMENT "Embedding schema migrations")
mocarc_module(store DEPS mocarc_motion PRIVATE_DEPS SQLite::SQLite3 mocarc_libpq_headers ${CMAKE_DL_LIBS})
target_sources(mocarc_store PRIVATE ${schema_cpp})

mocarc_module(service DEPS mocarc_store mocarc_codec mocarc_io mocarc_search nlohmann_json::nlohmann_json
              Threads::Threads)
mocarc_module(server DEPS mocarc_service PRIVATE_DEPS Boost::headers OpenSSL::SSL OpenSSL::Crypto
              ZLIB::ZLIB PkgConfig::BROTLI)
# Full debug information for Beast's templates takes minutes to build; line tables are enough
# for backtraces.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/server/http_session.cpp
                            ${PROJECT_SOURCE_DIR}/src/server/server.cpp
                            ${PROJECT_SOURCE_DIR}/tests/support/http_client.cpp
                            PROPERTIES COMPILE_OPTIONS -g1)

# The web page (web/, docs/web.md): bundled by web/build.mjs with the esbuild that `npm ci`
# installed in web/node_modules (scripts/setup.sh), then embedded as a generated source so that
# `mocarc serve` stays one file. Nothing is fetched here. Without node or web/node_modules the
# binary serves a page that says how to build it.
find_program(MOCARC_NODE node)
set(web_dir ${PROJECT_SOURCE_DIR}/web)
set(web_dist ${PROJECT_BINARY_DIR}/web)
set(web_cpp ${PROJECT_BINARY_DIR}/generated/web_assets_data.cpp)
set(web_budget_bytes 2097152)  # the embedded page adds at most 2 MB to the binary
if(MOCARC_NODE AND EXISTS ${web_dir}/node_modules/esbuild/package.json)
  set(MOCARC_WEB_BUILT ON)
  file(GLOB web_sources CONFIGURE_DEPENDS ${web_dir}/src/*)
  add_custom_command(
    OUTPUT ${web_dist}/index.html
    COMMAND ${MOCARC_NODE} ${web_dir}/build.mjs ${web_dist}
    DEPENDS ${web_sources} ${web_dir}/build.mjs ${web_dir}/package-lock.json
    WORKING_DIRECTORY ${web_dir}
    COMMENT "Bundling the web page (web/build.mjs)")
  add_custom_command(
    OUTPUT ${web_cpp}
    COMMAND ${CMAKE_COMMAND} -DDIR=${web_dist} -DOUT=${web_cpp} -DMAX_BYTES=${web_budget_bytes}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
    DEPENDS ${web_dist}/index.html ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
    COMMENT "Embedding the web page")
else()
  set(MOCARC_WEB_BUILT OFF)
  message(WARNING "node or web/node_modules is missing (run scripts/setup.sh): mocarc serve "
                  "will answer /ui/ with a page that says so, and the browser test is left out")
  add_custom_command(
    OUTPUT ${web_cpp}
    COMMAND ${CMAKE_COMMAND} -DDIR= -DOUT=${web_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
    DEPENDS ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
    COMMENT "Embedding no web page")
endif()
target_sources(mocarc_server PRIVATE ${web_cpp})

file(GLOB cli_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cli/*.cpp)
list(FILTER cli_sources EXCLUDE REGEX "main\\.cpp$")
add_library(mocarc_cli STATIC ${cli_sources})
target_include_directories(mocarc_cli PUBLIC ${PROJECT_SOURCE_DIR}/cli)
target_link_libraries(mocarc_cli PUBLIC mocarc_server mocarc_service CLI11::CLI11)
add_executable(mocarc ${PROJECT_SOURCE_DIR}/cli/main.cpp)
target_link_libraries(mocarc PRIVATE mocarc_cli)

add_executable(mocarc_bench ${PROJECT_SOURCE_DIR}/bench/bench_main.cpp)
target_link_libraries(mocarc_bench PRIVATE mocarc_service)
# The codec's decode alone, one thread (issue 17's decode target).
add_executable(mocarc_decode_bench ${PROJECT_SOURCE_DIR}/bench/decode_bench.cpp)
target_link_libraries(mocarc_decode_bench PRIVATE mocarc_service)
# Search by example: quality on labelled clips, query speed, feature cost (docs/performance.md).
add_executable(mocarc_search_bench ${PROJECT_SOURCE_DIR}/bench/search_bench.cpp)
target_link_libraries(mocarc_search_bench PRIVATE mocarc_service)

if(MOCARC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB support_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/support/*.cpp)
  add_library(mocarc_test_support STATIC ${support_sources})
  target_include_directories(mocarc_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(mocarc_test_support PUBLIC mocarc_service GTest::gtest mocarc_libpq_headers)
  target_compile_definitions(mocarc_test_support PUBLIC
    MOCARC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    MOCARC_CORPUS_DIR="${PROJECT_SOURCE_DIR}/../shared/corpus"
    MOCARC_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
    MOCARC_BINARY="$<TARGET_FILE:mocarc>")
  # One test program per module, one test file per header (tests/MODULE/NAME_test.cpp).
  foreach(module core math motion io codec search store service server cli)
    file(GLOB test_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${module}/*_test.cpp)
    if(test_sources)
      add_executable(${module}_tests ${test_sources})
      target_link_libraries(${module}_tests PRIVATE mocarc_test_support mocarc_cli GTest::gtest_main)
      add_dependencies(${module}_tests mocarc)
      # Listed when CTest runs, not when built: the PostgreSQL cases exist only where
      # MOCARC_TEST_POSTGRES_URI is set, and scripts/test.sh starts the cluster after the build.
      gtest_discover_tests(${module}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                           PROPERTIES TIMEOUT 600)
    endif()
  endforeach()
  # The page in a real browser (tests/web, docs/web.md): Debian's chromium and chromedriver,
  # driven by Debian's python3-selenium (so Debian's python, whatever python3 is first on PATH).
  if(MOCARC_WEB_BUILT)
    add_test(NAME web_browser
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/web/browser_test.py
                     --mocarc $<TARGET_FILE:mocarc> --data ${PROJECT_SOURCE_DIR}/tests/data
                     --artifacts ${PROJECT_BINARY_DIR}/web-artifacts)
    set_tests_properties(web_browser PROPERTIES TIMEOUT 300)
  endif()
  # The tests' HTTP client (tests/support/http_client.h) speaks plain HTTP and TLS and
  # decodes gzip and br.
  target_link_libraries(mocarc_test_support PRIVATE Boost::headers OpenSSL::SSL OpenSSL::Crypto
                        ZLIB::ZLIB PkgConfig::BROTLI)
endif()

if(MOCARC_FUZZ)
  add_subdirectory(fuzz)
endif()
