# Leaf: skin pressure field (wall, fluid), tactile probes, Merkel cells, skin meshes and tactile points.
add_library(fetalsim_contact STATIC skin.cc mesh_io.cc shapes.cc mass_properties.cc tactile_placement.cc
  pressure_field.cc mesh_query.cc self_contact.cc)
target_include_directories(fetalsim_contact PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_contact PUBLIC Eigen3::Eigen)
# The face loops: -O3 vectorises them, -fopenmp-simd lets the force sums be vectorised as its
# `omp simd reduction` asks (no threads; a fixed summation order for a given build).
set_source_files_properties(pressure_field.cc PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd")
# The self-contact face loops and the SDF build run at -O3 like the pressure field; no fused
# multiply-add even where a compiler flag would allow it, so that every tricubic kernel keeps
# the scalar sum's rounding (contact/self_contact.h, TricubicKernel).
set_source_files_properties(self_contact.cc PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off")
