# Leaf: skin pressure (wall, fluid), Merkel cells, skin meshes and tactile points.
add_library(fetalsim_contact STATIC skin.cc mesh_io.cc shapes.cc mass_properties.cc tactile_placement.cc)
target_include_directories(fetalsim_contact PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_contact PUBLIC Eigen3::Eigen)
