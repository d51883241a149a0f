"""DexDrummer: simulated robots that learn to drum.

Importing the package is cheap: the music layer needs neither torch nor MuJoCo,
so heavy modules are imported only by the subpackages that use them.
"""

__version__ = "0.1.0"
