# conf/grasps/five_finger.yaml's grip (the same joints, stick pose and arm-stroke servos) with back
# fingers that stay on the shaft through finger strokes: contacts that yield (back_timeconst 4.3 ms:
# about 0.005 mm per newton, a rubber pad's; the grip's stiffest, 0.002 mm/N, made the back fingers
# chatter on the shaft, touching 2-3 ms in every 10) and, for finger strokes only (finger_stroke), a
# ring finger that is a soft spring (2.08 N m/rad pressing 0.39 N m) and a middle at 43.6 pressing
# 0.31. Its finger stroke is conf/planner/five_finger_follow.yaml: `grasp-check mode=fingers
# task.grasp=five_finger_follow planner=five_finger_follow`. Found by (1+4)-ES runs (DEVELOPERS.md,
# "The back fingers on the shaft" and "Servos for the stroke, a stroke for the tempo"). Its arm
# strokes (grasp-check, 20 s) drift 9.4 / 9.6 mm unimanual, 8.6, 7.7 / 8.4, 7.8 bimanual.
hand_qpos:            # rad, the DG-5F joints rj_dg_<finger>_<joint>
  "1_1": 0.8225
  "1_2": -0.7664
  "1_3": 0.8827
  "1_4": -0.8946
  "2_1": -0.0663
  "2_2": 1.1027
  "2_3": 0.3053
  "2_4": 0.1122
  "3_1": 0.0216
  "3_2": 0.9194
  "3_3": 1.0887
  "3_4": 0.4556
  "4_1": -0.1404
  "4_2": 1.0541
  "4_3": 1.4615
  "4_4": 1.4329
  "5_1": 0.3679
  "5_2": 1.1489
  "5_3": 1.1150
  "5_4": 1.3655
fulcrum_in_palm: [0.07635, 0.03305, 0.09677]   # m, palm frame
axis_in_palm: [-0.00224, 0.81964, 0.57287]    # butt to tip, palm frame
squeeze: torque
squeeze_torque: [0.3, 0.3, 0.2, 0.2, 0.15]   # N m per flexion joint: thumb, index, middle, ring, little
flex_kp: [20, 20, 40, 40, 40]   # N m/rad per finger: the pinch softer than the back fingers, which drive the finger strokes
flex_kv: 0.01
flex_force: 1        # N m, the flexion servos' limit (stall 2.0)
pad_torsion: 0.002   # m, the pads' torsional friction (GraspSpec.pad_torsion)
pad_rolling: 0   # m, their rolling friction (GraspSpec.pad_rolling)
back_timeconst: 0.0043   # s, the back fingers' contact time constant (GraspSpec.back_timeconst)
finger_stroke:       # the finger strokes' own squeeze and servos (GraspSpec.finger_stroke); arm strokes keep the above
  squeeze_torque: [0.3, 0.3, 0.309, 0.393, 0.15]
  flex_kp: [20, 20, 43.6, 2.08, 40]   # the ring a spring that follows the shaft
