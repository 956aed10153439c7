# Validation cases run behind `agglo validate`, not in the unit-test suite.
