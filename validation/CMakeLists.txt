# Long validation runs live behind `agglo validate` (validation/README.md). The quick validation —
# solver verification plus the small DNS-DEM case, a few minutes — also runs under ctest so CI
# exercises the whole pipeline; `-L validation` selects it, `-LE validation` leaves it out.
add_test(NAME validate_quick
         COMMAND agglo validate --quick --source-dir ${PROJECT_SOURCE_DIR} --out ${CMAKE_BINARY_DIR}/validation-quick
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(validate_quick PROPERTIES LABELS validation TIMEOUT 1200 PROCESSORS 2)
