# goal state of maze11
- name: goal
  extras:
    row: 10.0
    col: 5.0
    steps: 0.0
