# The fetalsim command: run, resume, info, validate, analyze, compare, keys.
add_executable(fetalsim main.cc)
target_link_libraries(fetalsim PRIVATE fetalsim_validation fetalsim_scenarios CLI11::CLI11)
target_compile_definitions(fetalsim PRIVATE
  FETALSIM_VERSION="${PROJECT_VERSION}"
  FETALSIM_TOOLS_DIR="${CMAKE_SOURCE_DIR}/tools")
set_target_properties(fetalsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
fetalsim_link_engine(fetalsim)
