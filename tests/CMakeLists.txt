include(doctest)

add_executable(fetalsim_tests
  main.cc
  dynamics/test_cvode_cpodes.cc
  dynamics/test_delay_bank.cc
)
target_link_libraries(fetalsim_tests PRIVATE fetalsim_dynamics doctest::doctest)
fetalsim_link_engine(fetalsim_tests)
doctest_discover_tests(fetalsim_tests)
