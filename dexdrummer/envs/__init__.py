"""The simulated drum stage: MJCF models, the composer task, hit detection, the TorchRL env.

MuJoCo renders offscreen through EGL unless ``MUJOCO_GL`` says otherwise.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
