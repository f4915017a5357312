# Solid mechanics on 1 and 2 ranks: the spall rod (strength, Weibull damage seeded by particle id,
# tensile cut-offs) must give the same fields, damage included, to round-off.
add_test(NAME "mpi: spall on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> spall 32 1e-9)
set_tests_properties("mpi: spall on 1 and 2 ranks agree to round-off" PROPERTIES TIMEOUT 300)
# The same with time bins (strength, damage and the solid state predicted for sleeping particles).
add_test(NAME "mpi: spall with time bins on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> spall 32 1e-9
                 ${CMAKE_CURRENT_SOURCE_DIR}/mpi/spall_time_bins.json)
set_tests_properties("mpi: spall with time bins on 1 and 2 ranks agree to round-off" PROPERTIES TIMEOUT 300)
