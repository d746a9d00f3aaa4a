# Identification tests.
