# 8 rough key states of the 100 x 100 maze (paper Sec. 5.3 used 8): cells at 1/9 .. 8/9 of the shortest
# path from the start to the exit (599 steps), found by breadth-first search. Format: trl_common.state_files.
- name: 1/9 of the way
  extras: {row: 6, col: 72}
- name: 2/9 of the way
  extras: {row: 32, col: 56}
- name: 3/9 of the way
  extras: {row: 65, col: 66}
- name: 4/9 of the way
  extras: {row: 75, col: 74}
- name: 5/9 of the way
  extras: {row: 80, col: 52}
- name: 6/9 of the way
  extras: {row: 88, col: 34}
- name: 7/9 of the way
  extras: {row: 80, col: 43}
- name: 8/9 of the way
  extras: {row: 92, col: 25}
