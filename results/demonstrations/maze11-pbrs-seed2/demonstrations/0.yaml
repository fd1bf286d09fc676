# demonstration trajectory 0 (/work/exp/results/demonstrations/demonstration-maze11.yaml), in order
- name: 'shortest path: step 0 of 38, row 0 col 5'
  extras:
    row: 0.0
    col: 5.0
    steps: 0.0
- name: 'shortest path: step 1 of 38, row 0 col 6'
  extras:
    row: 0.0
    col: 6.0
    steps: 0.0
- name: 'shortest path: step 2 of 38, row 0 col 7'
  extras:
    row: 0.0
    col: 7.0
    steps: 0.0
- name: 'shortest path: step 3 of 38, row 0 col 8'
  extras:
    row: 0.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 4 of 38, row 0 col 9'
  extras:
    row: 0.0
    col: 9.0
    steps: 0.0
- name: 'shortest path: step 5 of 38, row 0 col 10'
  extras:
    row: 0.0
    col: 10.0
    steps: 0.0
- name: 'shortest path: step 6 of 38, row 1 col 10'
  extras:
    row: 1.0
    col: 10.0
    steps: 0.0
- name: 'shortest path: step 7 of 38, row 2 col 10'
  extras:
    row: 2.0
    col: 10.0
    steps: 0.0
- name: 'shortest path: step 8 of 38, row 2 col 9'
  extras:
    row: 2.0
    col: 9.0
    steps: 0.0
- name: 'shortest path: step 9 of 38, row 2 col 8'
  extras:
    row: 2.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 10 of 38, row 3 col 8'
  extras:
    row: 3.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 11 of 38, row 4 col 8'
  extras:
    row: 4.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 12 of 38, row 5 col 8'
  extras:
    row: 5.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 13 of 38, row 6 col 8'
  extras:
    row: 6.0
    col: 8.0
    steps: 0.0
- name: 'shortest path: step 14 of 38, row 6 col 7'
  extras:
    row: 6.0
    col: 7.0
    steps: 0.0
- name: 'shortest path: step 15 of 38, row 6 col 6'
  extras:
    row: 6.0
    col: 6.0
    steps: 0.0
- name: 'shortest path: step 16 of 38, row 6 col 5'
  extras:
    row: 6.0
    col: 5.0
    steps: 0.0
- name: 'shortest path: step 17 of 38, row 6 col 4'
  extras:
    row: 6.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 18 of 38, row 5 col 4'
  extras:
    row: 5.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 19 of 38, row 4 col 4'
  extras:
    row: 4.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 20 of 38, row 3 col 4'
  extras:
    row: 3.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 21 of 38, row 2 col 4'
  extras:
    row: 2.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 22 of 38, row 2 col 3'
  extras:
    row: 2.0
    col: 3.0
    steps: 0.0
- name: 'shortest path: step 23 of 38, row 2 col 2'
  extras:
    row: 2.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 24 of 38, row 3 col 2'
  extras:
    row: 3.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 25 of 38, row 4 col 2'
  extras:
    row: 4.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 26 of 38, row 5 col 2'
  extras:
    row: 5.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 27 of 38, row 6 col 2'
  extras:
    row: 6.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 28 of 38, row 6 col 1'
  extras:
    row: 6.0
    col: 1.0
    steps: 0.0
- name: 'shortest path: step 29 of 38, row 6 col 0'
  extras:
    row: 6.0
    col: 0.0
    steps: 0.0
- name: 'shortest path: step 30 of 38, row 7 col 0'
  extras:
    row: 7.0
    col: 0.0
    steps: 0.0
- name: 'shortest path: step 31 of 38, row 8 col 0'
  extras:
    row: 8.0
    col: 0.0
    steps: 0.0
- name: 'shortest path: step 32 of 38, row 9 col 0'
  extras:
    row: 9.0
    col: 0.0
    steps: 0.0
- name: 'shortest path: step 33 of 38, row 10 col 0'
  extras:
    row: 10.0
    col: 0.0
    steps: 0.0
- name: 'shortest path: step 34 of 38, row 10 col 1'
  extras:
    row: 10.0
    col: 1.0
    steps: 0.0
- name: 'shortest path: step 35 of 38, row 10 col 2'
  extras:
    row: 10.0
    col: 2.0
    steps: 0.0
- name: 'shortest path: step 36 of 38, row 10 col 3'
  extras:
    row: 10.0
    col: 3.0
    steps: 0.0
- name: 'shortest path: step 37 of 38, row 10 col 4'
  extras:
    row: 10.0
    col: 4.0
    steps: 0.0
- name: 'shortest path: step 38 of 38, row 10 col 5'
  extras:
    row: 10.0
    col: 5.0
    steps: 0.0
