# 5 rough key states of the grasp task, captured from its scripted solver by
# `python -m trl_sim.keyframe_capture grasp` and rounded. Checked by trl_sim.keyframe_files.
- name: start above the plane
  joints:
    shoulder_pan_joint: -1.8778
    shoulder_lift_joint: -1.4334
    elbow_joint: 2.0731
    wrist_1_joint: -2.2105
    wrist_2_joint: -1.5708
    wrist_3_joint: -0.307
    finger_left_joint: 0.0
    finger_right_joint: 0.0
  objects:
    cube:
    - 0.49
    - 0.134
    - 0.025
    - 1.0
    - 0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.4911
    target_y: -0.0151
    target_z: 0.15
    grip: 0.0
- name: above the cube
  joints:
    shoulder_pan_joint: -1.6804
    shoulder_lift_joint: -1.4014
    elbow_joint: 2.0458
    wrist_1_joint: -2.203
    wrist_2_joint: -1.5708
    wrist_3_joint: -0.0148
    finger_left_joint: 0.0
    finger_right_joint: -0.0
  objects:
    cube:
    - 0.49
    - 0.134
    - 0.0244
    - 1.0
    - -0.0
    - -0.0
    - -0.0
  extras:
    target_x: 0.4911
    target_y: 0.1249
    target_z: 0.15
    grip: 0.0
- name: fingers around the cube
  joints:
    shoulder_pan_joint: -1.5901
    shoulder_lift_joint: -1.1708
    elbow_joint: 2.1381
    wrist_1_joint: -2.5411
    wrist_2_joint: -1.5708
    wrist_3_joint: -0.0186
    finger_left_joint: 0.0
    finger_right_joint: 0.0
  objects:
    cube:
    - 0.49
    - 0.134
    - 0.0244
    - 1.0
    - -0.0
    - 0.0
    - -0.0
  extras:
    target_x: 0.4911
    target_y: 0.1249
    target_z: 0.03
    grip: 0.0
- name: lifting
  joints:
    shoulder_pan_joint: -1.5897
    shoulder_lift_joint: -1.1637
    elbow_joint: 2.1392
    wrist_1_joint: -2.5415
    wrist_2_joint: -1.5705
    wrist_3_joint: -0.0186
    finger_left_joint: 0.029
    finger_right_joint: 0.0152
  objects:
    cube:
    - 0.4897
    - 0.1326
    - 0.0234
    - 0.9999
    - 0.0135
    - -0.0028
    - 0.0005
  extras:
    target_x: 0.4911
    target_y: 0.1249
    target_z: 0.03
    grip: 1.0
- name: cube lifted
  joints:
    shoulder_pan_joint: -1.5896
    shoulder_lift_joint: -1.2293
    elbow_joint: 2.1122
    wrist_1_joint: -2.3669
    wrist_2_joint: -1.5708
    wrist_3_joint: -0.0186
    finger_left_joint: 0.0173
    finger_right_joint: 0.0183
  objects:
    cube:
    - 0.4771
    - 0.1249
    - 0.0479
    - 0.9998
    - 0.0111
    - 0.015
    - 0.0022
  extras:
    target_x: 0.4911
    target_y: 0.1249
    target_z: 0.09
    grip: 1.0
