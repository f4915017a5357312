# Serial vs. 2-rank agreement of whole runs (decomposition, halo, migration, reductions).
# Round-off differences arise only from the order of sums; they stay below 1e-9 of each field's scale.
add_test(NAME "mpi: sedov on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> sedov 16 1e-9)
add_test(NAME "mpi: sod on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> sod 30 1e-9)
# Noh runs the reconstructed viscosity, whose limiter reads the ghosts' velocity gradients.
add_test(NAME "mpi: noh on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> noh 16 1e-9)
set_tests_properties("mpi: sedov on 1 and 2 ranks agree to round-off" "mpi: sod on 1 and 2 ranks agree to round-off"
                     "mpi: noh on 1 and 2 ranks agree to round-off" PROPERTIES TIMEOUT 300)
# Individual time steps: bins, sync points and the neighbour limiter decided the same on 2 ranks.
add_test(NAME "mpi: sedov with time bins on 1 and 2 ranks agree to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> sedov 16 1e-9
                 ${CMAKE_CURRENT_SOURCE_DIR}/mpi/sedov_time_bins.json)
set_tests_properties("mpi: sedov with time bins on 1 and 2 ranks agree to round-off" PROPERTIES TIMEOUT 300)
include(${CMAKE_CURRENT_SOURCE_DIR}/mpi/solid_tests.cmake)
# Pairs across ranks are evaluated once by default (numerics.newton_across_ranks); the tests above
# run that path. This one keeps the other (each rank evaluates every pair of its own particles).
add_test(NAME "mpi: sedov with every cross-rank pair on both ranks agrees with 1 rank to round-off"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare_ranks.sh $<TARGET_FILE:deflect> sedov 16 1e-9
                 ${CMAKE_CURRENT_SOURCE_DIR}/mpi/sedov_pairs_on_both_ranks.json)
set_tests_properties("mpi: sedov with every cross-rank pair on both ranks agrees with 1 rank to round-off" PROPERTIES TIMEOUT 300)
# The work itself: pairs evaluated per step over 2 ranks equal 1 rank's with cross pairs once.
add_test(NAME "mpi: sedov on 2 ranks evaluates each pair once, as many as 1 rank"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/pair_work.sh $<TARGET_FILE:deflect> 16)
set_tests_properties("mpi: sedov on 2 ranks evaluates each pair once, as many as 1 rank" PROPERTIES TIMEOUT 300)
