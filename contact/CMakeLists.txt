add_library(fetalsim_contact INTERFACE)
target_include_directories(fetalsim_contact INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_contact INTERFACE Eigen3::Eigen)
