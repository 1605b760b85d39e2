# The engine: Simbody tree, state layout, ODE blocks, delay lines, RHS pipeline, CVODE driver,
# checkpoints. SUNDIALS is linked statically and before Simbody (DESIGN.md pitfall 2).
add_library(fetalsim_dynamics STATIC
  body.cc
  checkpoint.cc
  cvode_driver.cc
  integrator.cc
  semi_implicit_euler.cc
  simbody_integrator.cc
  delay_bank.cc
  engine.cc
  multibody.cc
  nvector_ops.cc
  simulation.cc
  linear_delay_block.cc
  muscle_bank_block.cc
  rest_state.cc
  skin_block.cc
  first_order_hold.cc
  spinal_circuit_block.cc
  torque_actuator_block.cc
  skin_measures.cc
)
target_include_directories(fetalsim_dynamics PUBLIC ${CMAKE_SOURCE_DIR})
# One PUBLIC list, in this order, so that every executable's link line has the SUNDIALS
# archive before libSimTKmath: the linker then takes N_VNew_Serial and the rest from SUNDIALS
# 6.4, not from the old copy Simbody exports (fetalsim_link_engine() adds --exclude-libs).
target_link_libraries(fetalsim_dynamics PUBLIC
  fetalsim_muscles fetalsim_neuro fetalsim_contact
  Eigen3::Eigen ZLIB::ZLIB SUNDIALS::cvode_static SimTKsimbody SimTKmath SimTKcommon)
# The vector kernels replace SUNDIALS' unoptimised ones (nvector_ops.h); -O3 lets GCC vectorise
# their element-wise loops (with run-time alias checks), which does not change their rounding.
set_source_files_properties(nvector_ops.cc PROPERTIES COMPILE_OPTIONS "-O3")
# The skin adapter's per-point loops stay at -O3 as before (the face loops are in contact/).
set_source_files_properties(skin_block.cc PROPERTIES COMPILE_OPTIONS "-O3")
# The circuit's tactile sums: -O3 vectorises their products (the sums stay in order, so the
# rounding is the same) now that the loop sits in an inlined neuro/ kernel, where -O2's
# very-cheap cost model no longer takes it.
set_source_files_properties(spinal_circuit_block.cc PROPERTIES COMPILE_OPTIONS "-O3")
