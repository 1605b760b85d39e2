#pragma once
// Optimised operations for SUNDIALS' serial N_Vector.
//
// Debian 12's SUNDIALS 6.4.1 is compiled without optimisation (its debian/rules sets
// -DCMAKE_C_FLAGS=-fcommon, which replaces the -O2 of dpkg-buildflags), so its vector kernels
// run at -O0: each element of a weighted norm costs a few nanoseconds of stack traffic, and
// CVODE's vector work was 40 % of a one-joint run (docs/performance.md). This file gives
// CVODE the same operations, compiled with our flags, by replacing the function pointers in a
// vector's ops table; CVODE's clones copy the table, so installing them on the vector passed to
// CVodeInit covers every vector the integrator and its solvers make.
//
// Each operation does the arithmetic of SUNDIALS' serial kernel (nvector_serial.c, 6.4.1) in the
// same order, element by element and, for reductions, in sequence, so that results are bit for
// bit those of the library's own kernels (checked by tests/dynamics/test_nvector_ops.cc).
// Operations we do not replace (the fused and vector-array ones) keep SUNDIALS' generic
// fallbacks, which call the replaced kernels.

#include <nvector/nvector_serial.h>

namespace fetalsim::dynamics {

// Replaces the serial kernels in v's ops table with the optimised ones. v must be a serial
// vector (N_VNew_Serial, N_VMake_Serial or a clone of one).
void installOptimisedSerialOps(N_Vector v);

}  // namespace fetalsim::dynamics
