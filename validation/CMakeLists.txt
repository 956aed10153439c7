# Long validation runs live behind `agglo validate` (validation/README.md). The quick validation —
# solver verification plus the small DNS-DEM case, a few minutes — also runs under ctest so CI
# exercises the whole pipeline; `-L validation` selects it, `-LE validation` leaves it out.
# It runs as the README says, without --source-dir: the program finds its data itself.
add_test(NAME validate_quick
         COMMAND agglo validate --quick --out ${CMAKE_BINARY_DIR}/validation-quick
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(validate_quick PROPERTIES LABELS validation TIMEOUT 1200 PROCESSORS 2)
