# demonstration trajectory 0 (/work/exp/results/demonstrations/demonstration-maze11-detour.yaml), in order
- name: 'with 2 detour(s): step 0 of 66, row 0 col 5'
  extras:
    row: 0.0
    col: 5.0
    steps: 0.0
- name: 'with 2 detour(s): step 1 of 66, row 0 col 6'
  extras:
    row: 0.0
    col: 6.0
    steps: 0.0
- name: 'with 2 detour(s): step 2 of 66, row 0 col 7'
  extras:
    row: 0.0
    col: 7.0
    steps: 0.0
- name: 'with 2 detour(s): step 3 of 66, row 0 col 8'
  extras:
    row: 0.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 4 of 66, row 0 col 9'
  extras:
    row: 0.0
    col: 9.0
    steps: 0.0
- name: 'with 2 detour(s): step 5 of 66, row 0 col 10'
  extras:
    row: 0.0
    col: 10.0
    steps: 0.0
- name: 'with 2 detour(s): step 6 of 66, row 1 col 10'
  extras:
    row: 1.0
    col: 10.0
    steps: 0.0
- name: 'with 2 detour(s): step 7 of 66, row 2 col 10'
  extras:
    row: 2.0
    col: 10.0
    steps: 0.0
- name: 'with 2 detour(s): step 8 of 66, row 2 col 9'
  extras:
    row: 2.0
    col: 9.0
    steps: 0.0
- name: 'with 2 detour(s): step 9 of 66, row 2 col 8'
  extras:
    row: 2.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 10 of 66, row 3 col 8'
  extras:
    row: 3.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 11 of 66, row 4 col 8'
  extras:
    row: 4.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 12 of 66, row 5 col 8'
  extras:
    row: 5.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 13 of 66, row 6 col 8'
  extras:
    row: 6.0
    col: 8.0
    steps: 0.0
- name: 'with 2 detour(s): step 14 of 66, row 6 col 7'
  extras:
    row: 6.0
    col: 7.0
    steps: 0.0
- name: 'with 2 detour(s): step 15 of 66, row 6 col 6'
  extras:
    row: 6.0
    col: 6.0
    steps: 0.0
- name: 'with 2 detour(s): step 16 of 66, row 6 col 5'
  extras:
    row: 6.0
    col: 5.0
    steps: 0.0
- name: 'with 2 detour(s): step 17 of 66, row 6 col 4'
  extras:
    row: 6.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 18 of 66, row 5 col 4'
  extras:
    row: 5.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 19 of 66, row 4 col 4'
  extras:
    row: 4.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 20 of 66, row 3 col 4'
  extras:
    row: 3.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 21 of 66, row 2 col 4'
  extras:
    row: 2.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 22 of 66, row 2 col 3'
  extras:
    row: 2.0
    col: 3.0
    steps: 0.0
- name: 'with 2 detour(s): step 23 of 66, row 2 col 2'
  extras:
    row: 2.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 24 of 66, row 3 col 2'
  extras:
    row: 3.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 25 of 66, row 4 col 2'
  extras:
    row: 4.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 26 of 66, row 5 col 2'
  extras:
    row: 5.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 27 of 66, row 6 col 2'
  extras:
    row: 6.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 28 of 66, row 6 col 1'
  extras:
    row: 6.0
    col: 1.0
    steps: 0.0
- name: 'with 2 detour(s): step 29 of 66, row 6 col 0'
  extras:
    row: 6.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 30 of 66, row 5 col 0'
  extras:
    row: 5.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 31 of 66, row 4 col 0'
  extras:
    row: 4.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 32 of 66, row 3 col 0'
  extras:
    row: 3.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 33 of 66, row 2 col 0'
  extras:
    row: 2.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 34 of 66, row 1 col 0'
  extras:
    row: 1.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 35 of 66, row 0 col 0'
  extras:
    row: 0.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 36 of 66, row 0 col 1'
  extras:
    row: 0.0
    col: 1.0
    steps: 0.0
- name: 'with 2 detour(s): step 37 of 66, row 0 col 2'
  extras:
    row: 0.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 38 of 66, row 0 col 1'
  extras:
    row: 0.0
    col: 1.0
    steps: 0.0
- name: 'with 2 detour(s): step 39 of 66, row 0 col 0'
  extras:
    row: 0.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 40 of 66, row 1 col 0'
  extras:
    row: 1.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 41 of 66, row 2 col 0'
  extras:
    row: 2.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 42 of 66, row 3 col 0'
  extras:
    row: 3.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 43 of 66, row 4 col 0'
  extras:
    row: 4.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 44 of 66, row 5 col 0'
  extras:
    row: 5.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 45 of 66, row 6 col 0'
  extras:
    row: 6.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 46 of 66, row 5 col 0'
  extras:
    row: 5.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 47 of 66, row 4 col 0'
  extras:
    row: 4.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 48 of 66, row 3 col 0'
  extras:
    row: 3.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 49 of 66, row 2 col 0'
  extras:
    row: 2.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 50 of 66, row 1 col 0'
  extras:
    row: 1.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 51 of 66, row 0 col 0'
  extras:
    row: 0.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 52 of 66, row 1 col 0'
  extras:
    row: 1.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 53 of 66, row 2 col 0'
  extras:
    row: 2.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 54 of 66, row 3 col 0'
  extras:
    row: 3.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 55 of 66, row 4 col 0'
  extras:
    row: 4.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 56 of 66, row 5 col 0'
  extras:
    row: 5.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 57 of 66, row 6 col 0'
  extras:
    row: 6.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 58 of 66, row 7 col 0'
  extras:
    row: 7.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 59 of 66, row 8 col 0'
  extras:
    row: 8.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 60 of 66, row 9 col 0'
  extras:
    row: 9.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 61 of 66, row 10 col 0'
  extras:
    row: 10.0
    col: 0.0
    steps: 0.0
- name: 'with 2 detour(s): step 62 of 66, row 10 col 1'
  extras:
    row: 10.0
    col: 1.0
    steps: 0.0
- name: 'with 2 detour(s): step 63 of 66, row 10 col 2'
  extras:
    row: 10.0
    col: 2.0
    steps: 0.0
- name: 'with 2 detour(s): step 64 of 66, row 10 col 3'
  extras:
    row: 10.0
    col: 3.0
    steps: 0.0
- name: 'with 2 detour(s): step 65 of 66, row 10 col 4'
  extras:
    row: 10.0
    col: 4.0
    steps: 0.0
- name: 'with 2 detour(s): step 66 of 66, row 10 col 5'
  extras:
    row: 10.0
    col: 5.0
    steps: 0.0
