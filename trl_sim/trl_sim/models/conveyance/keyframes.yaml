# 5 rough key states of the conveyance task, captured from its scripted solver by
# `python -m trl_sim.keyframe_capture conveyance` and rounded. Checked by trl_sim.keyframe_files.
- name: above the ball
  joints:
    crane_x: -0.0015
    crane_y: -0.0032
    crane_z: -0.0105
    finger_0_joint: 0.0017
    finger_1_joint: 0.0011
    finger_2_joint: -0.0008
  objects:
    ball:
    - 0.0
    - 0.0
    - 0.038
    - 1.0
    - 0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.0022
    target_y: 0.0019
    target_z: 0.0
    grip: 0.0
    green_basket: 0.0
- name: fingers around the ball
  joints:
    crane_x: 0.0022
    crane_y: 0.0019
    crane_z: -0.501
    finger_0_joint: 0.0
    finger_1_joint: -0.0
    finger_2_joint: 0.0
  objects:
    ball:
    - 0.0
    - 0.0
    - 0.038
    - 1.0
    - 0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.0022
    target_y: 0.0019
    target_z: -0.5
    grip: 0.0
    green_basket: 0.0
- name: ball lifted
  joints:
    crane_x: 0.0022
    crane_y: 0.0019
    crane_z: -0.4979
    finger_0_joint: 0.0205
    finger_1_joint: 0.0203
    finger_2_joint: 0.0203
  objects:
    ball:
    - 0.0016
    - 0.0018
    - 0.0377
    - 0.9997
    - -0.0159
    - 0.0166
    - 0.004
  extras:
    target_x: 0.0022
    target_y: 0.0019
    target_z: -0.5
    grip: 1.0
    green_basket: 0.0
- name: carrying to the green basket
  joints:
    crane_x: 0.0022
    crane_y: 0.0123
    crane_z: -0.2226
    finger_0_joint: 0.0474
    finger_1_joint: 0.0339
    finger_2_joint: 0.0309
  objects:
    ball:
    - -0.0152
    - 0.0113
    - 0.304
    - 0.9998
    - -0.016
    - -0.0071
    - 0.0019
  extras:
    target_x: 0.0022
    target_y: 0.0219
    target_z: -0.22
    grip: 1.0
    green_basket: 0.0
- name: over the green basket
  joints:
    crane_x: 0.3168
    crane_y: 0.3256
    crane_z: -0.2307
    finger_0_joint: 0.0605
    finger_1_joint: 0.0546
    finger_2_joint: 0.057
  objects:
    ball:
    - 0.3178
    - 0.3266
    - 0.2058
    - -0.5642
    - 0.0357
    - -0.8248
    - 0.0084
  extras:
    target_x: 0.3222
    target_y: 0.3219
    target_z: -0.22
    grip: 1.0
    green_basket: 0.0
