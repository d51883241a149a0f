"""DexDrummer: simulated robots that learn to drum.

Importing the package is cheap: the music layer needs neither torch nor MuJoCo,
so heavy modules are imported only by the subpackages that use them.

MuJoCo renders offscreen through EGL unless ``MUJOCO_GL`` says otherwise. That is set here, on the
package's first import: MuJoCo chooses its GL backend when it is imported, and several modules
import it before ``dexdrummer.envs`` (a training run's last evaluation video once failed that way,
MuJoCo having fallen back to GLFW with no display).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
