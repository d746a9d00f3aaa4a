- realism:
    name: x
