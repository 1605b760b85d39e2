# Leaf: spinal-neuron filter, BVP oscillator and circuit wiring (header-only kernels) and
# covariance learning.
add_library(fetalsim_neuro STATIC covariance_learning.cc)
target_include_directories(fetalsim_neuro PUBLIC ${CMAKE_SOURCE_DIR})
# The learning step's element-wise loops: -O3 vectorises them (with run-time alias checks),
# which does not change their rounding; the row norms stay sequential sums.
set_source_files_properties(covariance_learning.cc PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd")
