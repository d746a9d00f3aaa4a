realism:
  - name: x
  - sensor: {}
