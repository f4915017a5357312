# Solid mechanics on 1 and 2 ranks: the spall rod (strength, Weibull damage seeded by particle id,
# tensile cut-offs) must give the same fields, damage included, to round-off.
add_test(NAME "mpi: spall on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> spall 32 1e-9)
set_tests_properties("mpi: spall on 1 and 2 ranks agree to round-off" PROPERTIES TIMEOUT 300)
