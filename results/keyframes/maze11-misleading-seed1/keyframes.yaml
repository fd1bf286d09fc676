# keyframes of maze11 (/work/main/results/keyframes/keyframes-maze11-misleading.yaml)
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
- name: misleading0_row4_col10_11_steps_off_path
  extras:
    row: 4.0
    col: 10.0
    steps: 0.0
- name: misleading1_row10_col8_11_steps_off_path
  extras:
    row: 10.0
    col: 8.0
    steps: 0.0
