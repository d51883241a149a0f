# What every task preset shares (conf/task/*.yaml compose this first, then set their own keys).
# ???: each preset must set it (what tells the presets apart: hands, kit, song and strike depths).
name: ???
n_hands: ???               # 1 or 2
kit: ???                   # conf/kit/
song: ???
tempo_factor: ???          # the song slowed this many times
repeat: 1                  # the song this many times over, each pass whole bars after the last
segment_start_s: 0.0
segment_duration_s: null   # null: the whole song after the tempo factor
mapping: ???               # conf/mappings/
flam_window_s: 0.03
lead_in_s: 0.5
tail_s: 0.5
lookahead: 5               # control steps of the stick plan in each observation
control_timestep: 0.05     # 20 Hz policy
pd_hz: 100                 # the joint PD's command rate: the 20 Hz command is interpolated over 5 updates
pd_interpolate: true
physics_timestep: 0.001    # 1 ms: what the grasp needs (shared/reference/grasp_probe.md)
hit_window_s: 0.05
strike_press: ???          # the plan drives the stick bead this far below a drum head at a strike ...
cymbal_strike_press: ???   # ... and below a cymbal (deeper shook the stick loose on the ride) ...
piece_strike_press: null   # ... and per piece, over both (a table: task.piece_strike_press={snare:0.03})
                           # (the presets' depths are for five_finger, measured with play-all; matched.yaml played
                           # best with 0.04, 0.035 and, on the full kit, {snare: 0.045, hihat: 0.045, ride: 0.03})
debounce_s: 0.03
hand: dg5f                 # dexdrummer/envs/models/hands.py: dg5f (Tesollo DG-5F) or dg5f_no_little (its little finger removed)
grasp: five_finger         # conf/grasps/: five_finger (five fingers on the stick, finger strokes) or matched (the two-point pinch before it)
grasp_mode: reactive       # reactive: the policy drives the fingers; fixed: frozen at the grasp
stick_friction: 1.0
terminate_on_drop: true
drop_radius: 0.05
pedestal_height: 0.6
arm_spacing: 0.44
variation:
  stick_friction: 0.0      # half-width of a uniform variation per episode
  gain_scale: 0.0
  per: episode             # episode: drawn at every reset; env: drawn once per environment and kept
