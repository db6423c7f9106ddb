# bad robot: the file is a list, not a mapping
- name: robot
- limbs: []
