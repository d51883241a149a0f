# The deployment loop on the simulated twin (dexdrummer/deploy/robot.py, loop.py): the tracker's
# settings (tracker.yaml) and how the twin departs from the training stage. Compose it with
# `+deploy=sim_twin`; `dexdrummer deploy` takes `deploy.KEY=VALUE` overrides, and the shortcuts
# robot=, mode=, latency_ms=, noise_std=.
defaults:
  - tracker
  - _self_
robot: sim_twin           # the Robot implementation (robots: sim_twin)
mode: closed              # closed: the policy on tracked state; open: the actions of a clean episode replayed
latency_ms: 20.0          # command latency, simulated time: the servos follow the previous command this long
noise_std: 0.005          # rad, Gaussian noise on every joint reading
seed: 0
# The twin's camera: one render pass for RGB and depth at the tracker's resolution. Shadows,
# reflections and 4x multisampling take a 640x480 RGB-D frame from ~15-30 ms to ~130 ms on two
# software-rendering cores, more than a 50 ms tick; the tracked tail stays within 5 mm of the
# truth without them (tests/deploy/test_deploy.py).
render:
  msaa_samples: 0
  shadows: false
  reflections: false
  skybox: false
  async_capture: true     # rasterise each step's frame on the camera's own thread while the loop sleeps
loop:
  joint_limit_margin_rad: 0.02  # an arm joint reading closer than this to the Panda's limit stops the loop
  overrun_factor: 1.0           # a tick whose work takes longer than this many periods stops the loop
  policy_threads: 1             # torch threads for the policy (a small MLP: one is fastest)
  warmup_calls: 5               # policy calls before the first tick (TorchScript optimises on its first calls)
