# The engine: Simbody tree, state layout, ODE blocks, delay lines, RHS pipeline, CVODE driver,
# checkpoints. SUNDIALS is linked statically and before Simbody (DESIGN.md pitfall 2).
add_library(fetalsim_dynamics STATIC
  body.cc
  checkpoint.cc
  cvode_driver.cc
  delay_bank.cc
  engine.cc
  multibody.cc
  simulation.cc
  linear_delay_block.cc
)
target_include_directories(fetalsim_dynamics PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fetalsim_dynamics
  PUBLIC Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_static
  PUBLIC SimTKsimbody SimTKmath SimTKcommon)
