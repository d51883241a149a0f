# The stick grasp every episode starts from (right hand; the left hand mirrors it).
# Found by grasp synthesis (an antipodal pinch of the stick between the thumb pad and the index
# finger's middle phalanx, the stick at 66 degrees to the fingers, clear of every other link) and
# then chosen among the candidate grasps by simulated strike trials: see docs/notes/developers_log.md.
hand_qpos:            # rad, the DG-5F joints rj_dg_<finger>_<joint>
  "1_1": 0.6126
  "1_2": -0.7181
  "1_3": 0.2328
  "1_4": 0.5720
  "2_1": 0.0000
  "2_2": 1.0586
  "2_3": 1.5397
  "2_4": 0.7596
  "3_1": 0.0000
  "3_2": 0.6000
  "3_3": 0.6000
  "3_4": 0.3000
  "4_1": 0.0000
  "4_2": 0.6000
  "4_3": 0.6000
  "4_4": 0.3000
  "5_1": 0.4000
  "5_2": 0.2000
  "5_3": 0.6000
  "5_4": 0.3000
fulcrum_in_palm: [0.07249, 0.04132, 0.07406]   # m, the stick's fulcrum in the palm frame
axis_in_palm: [-0.73798, 0.53847, 0.40674]    # the stick's butt-to-tip direction in the palm frame
squeeze_rad: 0.6        # flexion targets this far past the grasp while closing: a bounded squeeze
close_s: 0.6            # the stick is held fixed (a stiff weld) while the fingers close
settle_max_s: 1.5       # then released and left until it is still in the palm frame ...
still_speed: 0.002      # ... below this speed (m/s) ...
still_angular: 0.05     # ... and this angular speed (rad/s) ...
still_window_s: 0.1     # ... for this long
relock_kp: 50.0         # flexion servos after settling: stiff, with the settled squeeze kept
relock_force_scale: 1.5
held_radius: 0.02       # the stick counts as held while its fulcrum stays this close to where it settled
