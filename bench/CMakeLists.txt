# Benchmarks: executables that print figures (never timed tests).
add_executable(bench_engine bench_engine.cc)
target_link_libraries(bench_engine PRIVATE fetalsim_scenarios)
fetalsim_link_engine(bench_engine)
add_executable(step_diagnosis step_diagnosis.cc)
target_link_libraries(step_diagnosis PRIVATE fetalsim_scenarios)
fetalsim_link_engine(step_diagnosis)
target_compile_definitions(bench_engine PRIVATE FETALSIM_MODEL_DIR="${CMAKE_SOURCE_DIR}/models")
