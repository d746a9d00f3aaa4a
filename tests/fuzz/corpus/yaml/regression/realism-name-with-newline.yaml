# A profile name with a newline (a quoted "\n") and a value validate() refuses: one located line.
realism:
  name: "two\nlines"
  sensor: {drift: 5}
