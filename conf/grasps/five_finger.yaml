# Written by `dexdrummer grasp-synth n_starts=64 seed=1 top=16` (task unimanual_exercise, physics step 1 ms): the best of 16 candidates by trial score 106.4.
# Search: cost 0.004, start 61; gaps to the shaft (mm): {'thumb': -0.5, 'index': -0.5, 'middle': -0.5, 'ring': -0.5, 'little': -0.5};
#   contacts along the stick from the fulcrum (mm, + toward the tip): {'thumb': 0.0, 'index': 8.0, 'middle': -29.8, 'ring': -55.3, 'little': -79.8};
#   deepest link into the stick 0.5 mm.
# Trials (grasp_trials.run_trials): settled fingers ['thumb', 'index', 'middle', 'ring'], settle move 0.6 mm;
#   wrist strokes hold 0.998, drift 1.05 mm; finger strokes hold 0.97, drift 3.63 mm, tip 75.9 mm;
#   finger contact fraction {'thumb': 0.99, 'index': 0.98, 'middle': 0.152, 'ring': 0.2, 'little': 0.018}.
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
# Finger strokes (planner.stroke=fingers, grasp-check mode=fingers) hold the same grip with back
# fingers that ride the shaft: their contacts yield like a rubber pad touched lightly (8 ms, about
# 0.017 mm per newton; at the arm strokes' stiffest, 0.002 mm/N, a light finger chatters on the
# shaft, touching 2-3 ms in every 10; at 4.3 ms, 0.005 mm/N, the ring touched 0.43-0.45 of a 4 Hz
# stroke, at 8 ms 0.50-0.52 with the same stroke, at 11 ms the stick drifted 5.9 mm), the ring is a
# soft spring (2.08 N m/rad) and the middle drives the downstroke (43.6 N m/rad). With
# conf/planner/default.yaml's stroke the middle and ring touch the shaft 55-76 % of a stroke,
# against 10-22 % on the arm strokes' settings (found by (1+4)-ES and CMA-ES runs: docs/notes/developers_log.md,
# "The back fingers on the shaft", "Servos for the stroke, a stroke for the tempo", "One grip, two
# holds" and "A steeper press, and the stick meeting the head as over the snare").
finger_stroke:       # GraspSpec.finger_stroke; arm strokes keep the above
  squeeze_torque: [0.3, 0.3, 0.309, 0.393, 0.15]
  flex_kp: [20, 20, 43.6, 2.08, 40]   # the ring a spring that follows the shaft
  back_timeconst: 0.008    # s, the back fingers' contacts (GraspSpec.back_timeconst)
