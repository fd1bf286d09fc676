# 14 rough key states of the pick_and_place task, captured from its scripted solver by
# `python -m trl_sim.keyframe_capture pick_and_place` and rounded. Checked by trl_sim.keyframe_files.
- name: step 0 of 260
  joints:
    agent_x: 0.2133
    agent_y: 0.459
    agent_yaw: 0.2741
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.01
    - 1.0
    - 0.0
    - 0.0
    - 0.0
    plate_1:
    - -0.7344
    - -0.7736
    - 0.01
    - 1.0
    - 0.0
    - 0.0
    - 0.0
    plate_2:
    - 0.5012
    - 0.6604
    - 0.01
    - 1.0
    - 0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.2133
    target_y: 0.459
    target_yaw: 0.2741
    held: -1.0
- name: step 20 of 260
  joints:
    agent_x: 0.1187
    agent_y: 0.3203
    agent_yaw: -2.1692
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - -0.0
    plate_1:
    - -0.7344
    - -0.7736
    - 0.0099
    - 1.0
    - 0.0
    - 0.0
    - -0.0
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - -0.0
  extras:
    target_x: 0.1118
    target_y: 0.3103
    target_yaw: -2.1694
    held: -1.0
- name: step 40 of 260
  joints:
    agent_x: -0.1639
    agent_y: -0.0763
    agent_yaw: -2.2243
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - 0.0
    - -0.0
    - 0.0
    plate_1:
    - -0.7344
    - -0.7736
    - 0.0099
    - 1.0
    - 0.0
    - 0.0
    - 0.0
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - 0.0
    - 0.0
    - 0.0
  extras:
    target_x: -0.1667
    target_y: -0.0796
    target_yaw: -2.1694
    held: -1.0
- name: step 60 of 260
  joints:
    agent_x: -0.3555
    agent_y: -0.312
    agent_yaw: -2.2242
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - -0.0
    plate_1:
    - -0.7344
    - -0.7736
    - 0.0099
    - 1.0
    - 0.0
    - 0.0
    - 0.0
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - 0.0
  extras:
    target_x: -0.356
    target_y: -0.3109
    target_yaw: -2.1694
    held: -1.0
- name: step 80 of 260
  joints:
    agent_x: -0.5448
    agent_y: -0.5433
    agent_yaw: -2.2242
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - -0.0
    plate_1:
    - -0.7344
    - -0.7736
    - 0.0099
    - 1.0
    - 0.0
    - 0.0
    - 0.0
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - 0.0
  extras:
    target_x: -0.5452
    target_y: -0.5422
    target_yaw: -2.1694
    held: -1.0
- name: step 100 of 260
  joints:
    agent_x: -0.6368
    agent_y: -0.6591
    agent_yaw: -1.0383
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - 0.0
    - -0.0
    - -0.0
    plate_1:
    - -0.5643
    - -0.7902
    - 0.1198
    - 0.8626
    - 0.0
    - 0.0
    - -0.5059
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - 0.0
  extras:
    target_x: -0.6379
    target_y: -0.6595
    target_yaw: -0.9476
    held: 1.0
- name: step 120 of 260
  joints:
    agent_x: -0.2837
    agent_y: -0.5602
    agent_yaw: 0.3879
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - 0.0
    - -0.0
    - -0.0
    plate_1:
    - -0.1446
    - -0.5034
    - 0.1197
    - 0.9813
    - 0.0
    - -0.0
    - 0.1926
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - 0.0
  extras:
    target_x: -0.2913
    target_y: -0.5621
    target_yaw: 0.4486
    held: 1.0
- name: step 139 of 260
  joints:
    agent_x: -0.0259
    agent_y: -0.4597
    agent_yaw: 0.2923
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0099
    - 1.0
    - 0.0
    - -0.0
    - 0.0
    plate_1:
    - 0.1172
    - -0.4147
    - 0.1198
    - 0.9884
    - -0.0
    - 0.0
    - 0.1519
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - 0.0
  extras:
    target_x: -0.0117
    target_y: -0.4564
    target_yaw: 0.2741
    held: 1.0
- name: step 159 of 260
  joints:
    agent_x: 0.1253
    agent_y: -0.3047
    agent_yaw: 1.1464
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3489
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - -0.0
    - 0.0
  extras:
    target_x: 0.1329
    target_y: -0.2855
    target_yaw: 1.1468
    held: -1.0
- name: step 179 of 260
  joints:
    agent_x: 0.3282
    agent_y: 0.1661
    agent_yaw: 1.3031
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3489
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.3329
    target_y: 0.1828
    target_yaw: 1.3213
    held: -1.0
- name: step 199 of 260
  joints:
    agent_x: 0.4287
    agent_y: 0.451
    agent_yaw: 1.3031
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3489
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.5012
    - 0.6604
    - 0.0099
    - 1.0
    - -0.0
    - 0.0
    - 0.0
  extras:
    target_x: 0.4316
    target_y: 0.4648
    target_yaw: 1.3213
    held: -1.0
- name: step 219 of 260
  joints:
    agent_x: 0.4511
    agent_y: 0.5217
    agent_yaw: 3.3249
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3488
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.3031
    - 0.4985
    - 0.1198
    - -0.0803
    - -0.0
    - -0.0
    - 0.9968
  extras:
    target_x: 0.4514
    target_y: 0.5212
    target_yaw: 3.4157
    held: 2.0
- name: step 239 of 260
  joints:
    agent_x: 0.352
    agent_y: 0.1306
    agent_yaw: 4.4629
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3488
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.3149
    - -0.0148
    - 0.1196
    - -0.6136
    - -0.0
    - -0.0
    - 0.7896
  extras:
    target_x: 0.3477
    target_y: 0.1142
    target_yaw: 4.4629
    held: 2.0
- name: step 259 of 260
  joints:
    agent_x: 0.2683
    agent_y: -0.1975
    agent_yaw: 4.4629
  objects:
    plate_0:
    - 0.2191
    - -0.3683
    - 0.0097
    - 1.0
    - -0.0008
    - 0.0001
    - -0.0
    plate_1:
    - 0.2208
    - -0.3488
    - 0.0295
    - 0.9745
    - -0.0015
    - 0.0005
    - 0.2242
    plate_2:
    - 0.2317
    - -0.341
    - 0.1061
    - -0.6136
    - -0.0
    - -0.0
    - 0.7896
  extras:
    target_x: 0.2662
    target_y: -0.2055
    target_yaw: 4.4629
    held: -1.0
