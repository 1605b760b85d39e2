cmake_minimum_required(VERSION 3.25)
project(fetalsim VERSION 0.1.0 LANGUAGES CXX C)

# C++17 only: Simbody 3.7's headers do not compile as C++20 (DESIGN.md pitfall 3).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Debian's libSimTK* are built without -DNDEBUG and StateImpl.h changes its class layout with
# NDEBUG, so every translation unit that sees Simbody headers must be compiled without it
# (DESIGN.md pitfall 1). We strip it from every configuration; debug-only checks use
# FETALSIM_DEBUG_CHECKS instead. No -march=native: it changes Eigen's alignment against the
# libfcl build (pitfall 5).
foreach(cfg CMAKE_CXX_FLAGS_RELEASE CMAKE_CXX_FLAGS_RELWITHDEBINFO CMAKE_CXX_FLAGS_MINSIZEREL
            CMAKE_C_FLAGS_RELEASE CMAKE_C_FLAGS_RELWITHDEBINFO CMAKE_C_FLAGS_MINSIZEREL)
  string(REPLACE "-DNDEBUG" "" ${cfg} "${${cfg}}")
endforeach()
set(CMAKE_CXX_FLAGS_RELEASE "-O2" CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g" CACHE STRING "" FORCE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Simbody 3.7 REQUIRED CONFIG)
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvode)
find_package(fcl 0.7 REQUIRED CONFIG)
find_package(tomlplusplus 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)  # the checkpoints' CRC-32
find_package(doctest REQUIRED CONFIG)

# Git revision for provenance.toml and --version, taken at every build (a stale configure-time
# value once labelled runs with an older revision): cmake/git_revision.cmake writes
# fetalsim_revision.cc, rewritten only when the revision (or "-dirty") changes.
set(FETALSIM_REVISION_CC ${CMAKE_BINARY_DIR}/generated/fetalsim_revision.cc)
add_custom_target(fetalsim_revision_file
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${FETALSIM_REVISION_CC}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${FETALSIM_REVISION_CC}
  COMMENT "git revision")
add_library(fetalsim_revision STATIC ${FETALSIM_REVISION_CC})
add_dependencies(fetalsim_revision fetalsim_revision_file)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# SUNDIALS must come before Simbody on the link line and be linked statically with its symbols
# kept out of the dynamic symbol table: libSimTKmath exports the old SUNDIALS symbols of its
# bundled CPodes under the same names (DESIGN.md pitfall 2). fetalsim_link_engine() applies this
# to every executable that links the engine.
function(fetalsim_link_engine target)
  target_link_options(${target} PRIVATE "-Wl,--exclude-libs,ALL")
endfunction()

add_subdirectory(dynamics)
add_subdirectory(muscles)
add_subdirectory(neuro)
add_subdirectory(contact)
add_subdirectory(scenarios)
add_subdirectory(validation)
add_subdirectory(cli)
add_subdirectory(bench)

enable_testing()
add_subdirectory(tests)

# Fuzz targets for the input readers (libFuzzer: clang only). tools/fuzz.sh builds and runs them.
option(FETALSIM_FUZZ "build the fuzz targets of the input readers (clang, tests/fuzz)" OFF)
if(FETALSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FETALSIM_FUZZ needs clang++ (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_subdirectory(tests/fuzz)
endif()
