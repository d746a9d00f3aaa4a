# A profile name with leading and trailing spaces (quoted, so YAML keeps them) and a profile
# otherwise valid: the loader refuses the name at its key (it is recorded in each log's
# one-line metadata, where the spaces would not show).
realism:
  name: " padded "
  sensor: {drift: 0.01}
