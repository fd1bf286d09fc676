# keyframes of maze11: 1/3 of the way, 2/3 of the way, then 2 detour cells of the unreasonable demonstration
- name: 1/3 of the way
  extras:
    row: 6.0
    col: 8.0
    steps: 0.0
- name: 2/3 of the way
  extras:
    row: 4.0
    col: 2.0
    steps: 0.0
- name: misleading0_row0_col2_8_steps_off_path
  extras:
    row: 0.0
    col: 2.0
    steps: 0.0
- name: misleading1_row0_col0_6_steps_off_path
  extras:
    row: 0.0
    col: 0.0
    steps: 0.0
