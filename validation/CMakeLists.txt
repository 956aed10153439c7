# Long validation runs live behind `agglo validate` (validation/README.md). The quick validation —
# solver verification plus the small DNS-DEM case, a few minutes — also runs under ctest so CI
# exercises the whole pipeline; `-L validation` selects it, `-LE validation` leaves it out.
# It runs as the README says, without --source-dir: the program finds its data itself. It passes
# when every check passes but the known disagreements of the model with the DNS-DEM
# (known_disagreements.txt), which must still fail (quick_validation.cmake).
add_test(NAME validate_quick
         COMMAND ${CMAKE_COMMAND} -DAGGLO=$<TARGET_FILE:agglo> -DOUT=${CMAKE_BINARY_DIR}/validation-quick
                 -DKNOWN=${CMAKE_CURRENT_SOURCE_DIR}/known_disagreements.txt
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/quick_validation.cmake
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(validate_quick PROPERTIES LABELS validation TIMEOUT 1200 PROCESSORS 2)
