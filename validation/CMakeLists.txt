# Validation cases with stated references and tolerances (run by `fetalsim validate`).
add_library(fetalsim_validation STATIC cases.cc kernel_cases.cc)
target_include_directories(fetalsim_validation PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_validation PUBLIC fetalsim_scenarios)
target_compile_definitions(fetalsim_validation PUBLIC FETALSIM_MODEL_DIR="${CMAKE_SOURCE_DIR}/models")
