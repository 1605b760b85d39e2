# Leaf: spinal-neuron filter, BVP oscillator (header-only kernels) and learning.
add_library(fetalsim_neuro INTERFACE)
target_include_directories(fetalsim_neuro INTERFACE ${CMAKE_SOURCE_DIR})
