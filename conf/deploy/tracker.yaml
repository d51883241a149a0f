# The stick tracker (dexdrummer/deploy/tracker.py): the painted butt of the stick, seen by a
# RealSense-like RGB-D camera about 1 m from the stick's working area. Compose it onto the root
# config with `+deploy=tracker`; override keys as `deploy.min_pixels=50`.
camera:
  name: tracker           # in the twin, added to the stage at run time (dexdrummer.deploy.camera.make_twin_env)
  pos: [0.30, -1.00, 1.40]    # world (= robot) frame, metres: to the right of the arm and above the hand,
                              # where the five-finger grip leaves the painted butt in view (from the old
                              # [0.80, -0.95, 1.25], in front, the thumb hid all but 13 of its pixels)
  target: [0.30, -0.20, 0.82] # where it looks: between the hand's start and the drum pad
  fovy_deg: 42.5          # a D435 colour stream at 640x480 (fy about 615 px)
width: 640
height: 480
fps: 30
# The paint is green (rgba 0.1, 0.8, 0.2: hue 125 degrees). Hue in degrees [0, 360) (low > high
# wraps through 0, for a red paint); saturation and value in [0, 1]. The value floor keeps the
# paint's shaded side and drops the dark grey floor.
hsv:
  low: [95.0, 0.45, 0.15]
  high: [155.0, 1.0, 1.0]
min_pixels: 30            # a smaller blob is noise or a paint mostly hidden: not confident
hold_s: 0.2               # how long the last good estimate stands in when the paint is hidden
paint_radius_m: 0.0075    # the painted sleeve's radius (the stick's 7 mm plus the paint)
depth_range_m: [0.1, 3.0] # depths outside are invalid (a RealSense reports 0 where it has none)
