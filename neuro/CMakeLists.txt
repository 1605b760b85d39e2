# Leaf: spinal-neuron filter, BVP oscillator and circuit wiring (header-only kernels) and
# covariance learning.
add_library(fetalsim_neuro STATIC covariance_learning.cc)
target_include_directories(fetalsim_neuro PUBLIC ${CMAKE_SOURCE_DIR})
