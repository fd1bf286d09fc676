# 8 rough key states of the 100 x 100 maze (paper Sec. 5.3 used 8): cells at 1/9 .. 8/9 of the shortest
# path from the start to the exit (599 steps), found by breadth-first search.
- name: 1/9 of the way
  cell: [6, 72]
- name: 2/9 of the way
  cell: [32, 56]
- name: 3/9 of the way
  cell: [65, 66]
- name: 4/9 of the way
  cell: [75, 74]
- name: 5/9 of the way
  cell: [80, 52]
- name: 6/9 of the way
  cell: [88, 34]
- name: 7/9 of the way
  cell: [80, 43]
- name: 8/9 of the way
  cell: [92, 25]
