# keyframes of maze11 (/work/exp/results/demonstrations/keyframes-maze11.yaml)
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
