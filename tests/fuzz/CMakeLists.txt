# Fuzz targets for the input readers (option FETALSIM_FUZZ, clang only; tools/fuzz.sh builds
# them in build-fuzz/ and runs them). The readers are compiled here from their sources with
# libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer (every finding stops the run);
# they need Eigen, toml++ and tinyxml2, not Simbody or SUNDIALS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZ_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
set(FETALSIM_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
add_library(fetalsim_fuzz_readers STATIC
  ${CMAKE_SOURCE_DIR}/scenarios/input_limits.cc
  ${CMAKE_SOURCE_DIR}/scenarios/scenario.cc
  ${CMAKE_SOURCE_DIR}/scenarios/model_file.cc
  ${CMAKE_SOURCE_DIR}/scenarios/mjcf_reader.cc
  ${CMAKE_SOURCE_DIR}/contact/mesh_io.cc
  ${CMAKE_SOURCE_DIR}/contact/shapes.cc
  ${CMAKE_SOURCE_DIR}/contact/mass_properties.cc
  ${CMAKE_SOURCE_DIR}/contact/tactile_placement.cc
  ${CMAKE_SOURCE_DIR}/contact/skin.cc
  ${CMAKE_SOURCE_DIR}/dynamics/body.cc
)
# main's readers record the files they read (scenarios/input_files.cc, from the run-folder work):
# linked in when present, so that the fuzz targets build before and after that merge.
if(EXISTS ${CMAKE_SOURCE_DIR}/scenarios/input_files.cc)
  target_sources(fetalsim_fuzz_readers PRIVATE ${CMAKE_SOURCE_DIR}/scenarios/input_files.cc)
endif()
# The library is instrumented for coverage but has no fuzzer main (fuzzer-no-link).
target_compile_options(fetalsim_fuzz_readers PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                       -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
target_include_directories(fetalsim_fuzz_readers PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_fuzz_readers PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus PkgConfig::FUZZ_TINYXML2)

foreach(t scenario model mjcf)
  add_executable(fetalsim_fuzz_${t} fuzz_${t}.cc)
  target_compile_options(fetalsim_fuzz_${t} PRIVATE ${FETALSIM_FUZZ_FLAGS})
  target_link_options(fetalsim_fuzz_${t} PRIVATE ${FETALSIM_FUZZ_FLAGS})
  target_link_libraries(fetalsim_fuzz_${t} PRIVATE fetalsim_fuzz_readers)
  target_compile_definitions(fetalsim_fuzz_${t} PRIVATE FETALSIM_FUZZ_MESH_DIR="${CMAKE_SOURCE_DIR}/tests/data/mjcf")
  set_target_properties(fetalsim_fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
