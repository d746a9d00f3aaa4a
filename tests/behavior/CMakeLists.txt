# Behaviour tests (owned with libs/behavior).
