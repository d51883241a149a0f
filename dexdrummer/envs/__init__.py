"""The simulated drum stage: MJCF models, the composer task, hit detection, the TorchRL env.

MuJoCo renders offscreen through EGL unless ``MUJOCO_GL`` says otherwise (set in ``dexdrummer``).
"""
