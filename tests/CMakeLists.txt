include(doctest)

add_executable(fetalsim_tests
  main.cc
  dynamics/test_cvode_cpodes.cc
  dynamics/test_cvode_driver.cc
  dynamics/test_solver_tolerances.cc
  dynamics/test_delay_bank.cc
  dynamics/test_tactile_drive.cc
  dynamics/test_root_finding.cc
  dynamics/test_integrators.cc
  dynamics/test_measures.cc
  dynamics/test_multibody.cc
  dynamics/test_no_allocation.cc
  dynamics/test_nvector_ops.cc
  dynamics/test_simulation.cc
  dynamics/test_simple_model.cc
  dynamics/test_structured_solver.cc
  dynamics/test_sensors_between_steps.cc
  scenarios/test_hdf5_sink.cc
  scenarios/test_integrator_study.cc
  scenarios/test_results_journal.cc
  scenarios/test_fetal_body.cc
  scenarios/test_mjcf_reader.cc
  scenarios/test_model_equivalence.cc
  scenarios/test_model_file.cc
  scenarios/test_muscle_geometry.cc
  scenarios/test_muscle_table.cc
  scenarios/test_self_contact_model.cc
  scenarios/test_scenario.cc
  muscles/test_muscles.cc
  muscles/test_path_wrap.cc
  neuro/test_circuit_learning.cc
  neuro/test_neuro.cc
  neuro/test_covariance_learning.cc
)
target_link_libraries(fetalsim_tests PRIVATE fetalsim_scenarios fetalsim_dynamics fetalsim_muscles fetalsim_neuro doctest::doctest
  ${HDF5_C_LIBRARIES})
target_include_directories(fetalsim_tests PRIVATE ${HDF5_INCLUDE_DIRS})  # results.h5 read back
fetalsim_link_engine(fetalsim_tests)
target_compile_definitions(fetalsim_tests PRIVATE FETALSIM_MODEL_DIR="${CMAKE_SOURCE_DIR}/models"
                           FETALSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
doctest_discover_tests(fetalsim_tests)

# The contact leaf alone (plain C++ and Eigen): its own executable, so it builds and runs
# without the engine.
add_executable(fetalsim_contact_tests
  main.cc
  contact/test_mass_properties.cc
  contact/test_mesh_io.cc
  contact/test_mesh_query.cc
  contact/test_pressure_field.cc
  contact/test_shapes.cc
  contact/test_tactile_placement.cc
  contact/test_self_contact.cc
)
target_link_libraries(fetalsim_contact_tests PRIVATE fetalsim_contact doctest::doctest)
doctest_discover_tests(fetalsim_contact_tests TEST_PREFIX "contact.")

# MJCF files against MuJoCo itself (libmujoco-dev, a test-only dependency): a separate
# executable, so the main tests and the engine never link MuJoCo.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
  add_executable(fetalsim_mujoco_tests main.cc scenarios/test_mjcf_mujoco.cc scenarios/test_chain_mujoco.cc)
  target_include_directories(fetalsim_mujoco_tests PRIVATE ${MUJOCO_INCLUDE_DIR})
  target_link_libraries(fetalsim_mujoco_tests PRIVATE fetalsim_scenarios fetalsim_dynamics doctest::doctest
                        ${MUJOCO_LIBRARY})
  target_compile_definitions(fetalsim_mujoco_tests PRIVATE FETALSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                             FETALSIM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                             FETALSIM_MODEL_DIR="${CMAKE_SOURCE_DIR}/models"
                             FETALSIM_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenarios")
  fetalsim_link_engine(fetalsim_mujoco_tests)
  doctest_discover_tests(fetalsim_mujoco_tests)
else()
  message(STATUS "MuJoCo not found: the MJCF comparison with MuJoCo (fetalsim_mujoco_tests) is not built")
endif()

# The strict HDF5 comparer the command-line tests use (tests/tools/h5compare.py), checked on
# small files that differ in each way a broken results.h5 could.
add_test(NAME h5compare.selftest COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_h5compare.py
         ${CMAKE_CURRENT_SOURCE_DIR}/tools/h5compare.py)
# The regime map's seed-by-seed comparison (tools/regime_runs_compare.py) on tables known by hand.
add_test(NAME regime_runs_compare.selftest COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_regime_runs_compare.py
         ${CMAKE_SOURCE_DIR}/tools/regime_runs_compare.py)
# The skin sensors' error against a reference on the same physics (tools/touch_accuracy.py).
add_test(NAME touch_accuracy.selftest COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_touch_accuracy.py
         ${CMAKE_SOURCE_DIR}/tools/touch_accuracy.py)

# Command-line tests: exit codes, determinism, kill and resume, the validation cases.
set(FETALSIM_BIN $<TARGET_FILE:fetalsim>)
add_test(NAME cli.bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh ${FETALSIM_BIN})
add_test(NAME cli.bad_model COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_model.sh ${FETALSIM_BIN})
add_test(NAME cli.example_model COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/example_model.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.determinism COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/determinism.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.fetus_layouts COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fetus_layouts.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.fetus_alive COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fetus_alive.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.measures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/measures.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.info_solver COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/info_solver.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.progress COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/progress.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.prefix_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/prefix_runs.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.resume_methods COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_methods.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/delayed_feedback.toml)
add_test(NAME cli.resume_weights COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_weights.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/default.toml)
# 24 kills each (half inside a write of results.h5 or its journal), on a Newton scenario and
# a fixed-point one, with a checkpoint every 0.25 s; then resume, and compare strictly.
add_test(NAME cli.kill_resume_newton COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/default.toml 10 24 11 --set output.checkpoint_interval=0.25)
add_test(NAME cli.kill_resume_fixed_point COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml 12 24 5 --set output.checkpoint_interval=0.25
         --set output.q.rate=1000 --set output.u.rate=1000)
add_test(NAME cli.resume_sensors_between_steps COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_sensors.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/default.toml skin)
add_test(NAME cli.resume_spindles_between_steps COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_sensors.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/default.toml spindles)
add_test(NAME cli.spindles_between_steps COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/spindles_between_steps.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/default.toml)
add_test(NAME cli.disk_full COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disk_full.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.resume_checks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_checks.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR})
add_test(NAME validate COMMAND ${FETALSIM_BIN} validate)
add_test(NAME cli.validate_names COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/validate_names.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/chain.toml)
add_test(NAME cli.solver_failure COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/solver_failure.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/delay_equation.toml)
add_test(NAME cli.analyze COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/analyze.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME cli.analyze_injection COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/analyze_injection.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
add_test(NAME bench.posture_stability COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/posture_stability.sh
         $<TARGET_FILE:posture_stability> ${CMAKE_SOURCE_DIR}/scenarios/pendulum.toml)
add_test(NAME cli.provenance COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/provenance.sh ${FETALSIM_BIN} ${CMAKE_SOURCE_DIR})
# ctest splits a discovered test name at ';' into names that run nothing and pass: refuse them.
add_test(NAME meta.test_names_without_semicolons
  COMMAND bash -c "! grep -rn 'TEST_CASE(\"[^\"]*;' '${CMAKE_CURRENT_SOURCE_DIR}'")
add_test(NAME cli.study COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/study.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/pendulum.toml)
add_test(NAME cli.study_statistics COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/study_statistics.sh ${FETALSIM_BIN}
         ${CMAKE_SOURCE_DIR}/scenarios/simple_uneven.toml)
