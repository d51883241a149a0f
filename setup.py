"""The package layout; everything else about the package is in pyproject.toml.

``conf/`` and ``sweeps/`` stay at the top of the repository (the design asks for it) and ship
inside the package as ``dexdrummer._conf`` and ``dexdrummer._sweeps``, so that an installed wheel
finds them from any working directory (``dexdrummer/paths.py``). pyproject.toml's own package
settings can map folders but cannot add mapped ones to a ``find`` of the rest, hence this file.
"""

from setuptools import find_namespace_packages, setup

SHIPPED = {"dexdrummer._conf": "conf", "dexdrummer._sweeps": "sweeps"}
# Each folder of YAML files is a (data-only) package of its own: setuptools ships a folder's files
# with the package that the folder is.
DATA_PACKAGES = [f"{name}.{sub}" if sub else name for name, folder in SHIPPED.items()
                 for sub in ["", *find_namespace_packages(where=folder)]]

setup(
    # hydra_plugins.dexdrummer_slurm: the sweeps' SLURM launcher (hydra makes launchers only from there).
    packages=find_namespace_packages(include=["dexdrummer", "dexdrummer.*", "hydra_plugins.dexdrummer_slurm"])
    + DATA_PACKAGES,
    package_dir=SHIPPED,
    package_data={name: ["*.yaml"] for name in DATA_PACKAGES},
)
