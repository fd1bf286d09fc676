# goal state of maze40
- name: goal
  extras:
    row: 39.0
    col: 20.0
    steps: 0.0
