find_package(GTest REQUIRED)

add_executable(cfddem_tests mpi_main.cpp unit/test_schema.cpp unit/test_models.cpp unit/test_closures.cpp mpi/test_verification.cpp mpi/test_pressure.cpp mpi/test_dem.cpp mpi/test_coupling.cpp mpi/test_bubbles.cpp mpi/test_stability.cpp)
target_link_libraries(cfddem_tests PRIVATE cfddem_app GTest::gtest)

# Every MPI test binary runs at 1, 2 and 4 ranks (4 oversubscribes a 2-core machine).
foreach(np 1 2 4)
  add_test(NAME mpi_np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe $<TARGET_FILE:cfddem_tests>
                   --gtest_filter=-*Slow.*)
  set_tests_properties(mpi_np${np} PROPERTIES PROCESSORS ${np} TIMEOUT 1200
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
endforeach()

# Migration through rank corners needs a 2 x 2 x 2 split: the migration test once more at 8 ranks.
add_test(NAME dem_migration_np8
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 8 --oversubscribe $<TARGET_FILE:cfddem_tests> --gtest_filter=Dem.Migration*)
set_tests_properties(dem_migration_np8 PROPERTIES PROCESSORS 2 TIMEOUT 600
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")

# Long runs (tens of seconds), once at 2 ranks.
add_test(NAME dem_settled_bed_np2
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe $<TARGET_FILE:cfddem_tests> --gtest_filter=DemSlow.*)
set_tests_properties(dem_settled_bed_np2 PROPERTIES PROCESSORS 2 TIMEOUT 1200
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")

# The command line: bad input stops with the message, --check prints the resolved case, docs are current.
add_test(NAME cli_bad_key COMMAND cfddem --check ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_key.yaml)
set_tests_properties(cli_bad_key PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_bad_key_message COMMAND sh -c "$<TARGET_FILE:cfddem> --check ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_key.yaml 2>&1 | grep -q \"bad_key.yaml:6:3: gas.viscosty: unknown key; did you mean 'gas.viscosity'\"")
add_test(NAME cli_check_resolved COMMAND cfddem --check ${PROJECT_SOURCE_DIR}/cases/hot_jet/case.yaml)
set_tests_properties(cli_check_resolved PROPERTIES PASS_REGULAR_EXPRESSION "cfl: 0.5")
add_test(NAME docs_case_format_current
         COMMAND sh -c "$<TARGET_FILE:cfddem> --schema | diff -u ${PROJECT_SOURCE_DIR}/docs/case-format.md -")
add_test(NAME bubble_cases_current COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/bubble_cases.py --check)
# every bubble case is a valid case file
add_test(NAME bubble_cases_valid
         COMMAND sh -c "for f in ${PROJECT_SOURCE_DIR}/cases/bubble/*.yaml; do $<TARGET_FILE:cfddem> --check $f > /dev/null || exit 1; done")
add_test(NAME output_xdmf_readback
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/check_output.py $<TARGET_FILE:cfddem> ${CMAKE_CURRENT_BINARY_DIR}/xdmf_case)
set_tests_properties(output_xdmf_readback PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")

# PETSc options reach PETSc from the case's petsc: section and from the command line.
set(_mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
add_test(NAME cli_petsc_section COMMAND ${MPIEXEC_EXECUTABLE} -np 2 --oversubscribe $<TARGET_FILE:cfddem> ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.yaml)
set_tests_properties(cli_petsc_section PROPERTIES PASS_REGULAR_EXPRESSION "Linear solve converged due to" ENVIRONMENT "${_mpi_env}"
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli_log_view COMMAND ${MPIEXEC_EXECUTABLE} -np 2 --oversubscribe $<TARGET_FILE:cfddem> ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.yaml -log_view)
set_tests_properties(cli_log_view PROPERTIES PASS_REGULAR_EXPRESSION "Performance Summary" ENVIRONMENT "${_mpi_env}"
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# A DEM time step above a third of the collision time stops the run with a message naming the key.
add_test(NAME cli_dem_dt_too_large
         COMMAND sh -c "${MPIEXEC_EXECUTABLE} -np 2 --oversubscribe $<TARGET_FILE:cfddem> ${CMAKE_CURRENT_SOURCE_DIR}/data/dem_dt_too_large.yaml 2>&1; test $? -ne 0")
set_tests_properties(cli_dem_dt_too_large PROPERTIES PASS_REGULAR_EXPRESSION "particles.dt = 5.000e-05 s is more than a third of the collision time"
                     ENVIRONMENT "${_mpi_env}" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The paper's packed-bed heating test (section 3): cross-section averaged water temperatures against the
# two-equation analytical solution, max |dT*| below 0.02 once the inlet front (a jump the grid cannot
# carry) has decayed (t >= 2 s).
add_test(NAME packed_bed_heating_np2
         COMMAND sh -c "rm -rf out/packed_bed_heating && ${MPIEXEC_EXECUTABLE} -np 2 --oversubscribe $<TARGET_FILE:cfddem> ${PROJECT_SOURCE_DIR}/cases/packed_bed_heating/case.yaml && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/packed_bed.py out/packed_bed_heating --from 2 --max 0.01"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(packed_bed_heating_np2 PROPERTIES ENVIRONMENT "${_mpi_env}")

# Minimum fluidization (cases/minimum_fluidization, about 7 min at 2 ranks): under a slow velocity ramp the
# bed pressure drop levels off at the bed weight within 3 %; u_mf is reported against Wen-Yu and Ergun.
add_test(NAME minimum_fluidization_np2
         COMMAND sh -c "rm -rf out/minimum_fluidization && ${MPIEXEC_EXECUTABLE} -np 2 --oversubscribe $<TARGET_FILE:cfddem> ${PROJECT_SOURCE_DIR}/cases/minimum_fluidization/case.yaml && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/min_fluidization.py out/minimum_fluidization ${PROJECT_SOURCE_DIR}/cases/minimum_fluidization/case.yaml --plateau-tol 0.03"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(minimum_fluidization_np2 PROPERTIES ENVIRONMENT "${_mpi_env}" PROCESSORS 2 TIMEOUT 2400)

# A run that breaks down stops with the step, the place and the quantity, and leaves its earlier snapshots
# intact (issue 5's stability requirement).
add_test(NAME breakdown_message_and_intact_output
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_breakdown.py ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:cfddem>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/breakdown.yaml out/breakdown)
set_tests_properties(breakdown_message_and_intact_output PROPERTIES ENVIRONMENT "${_mpi_env}"
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
