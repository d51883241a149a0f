"""The stage a little off: noisy joint readings, a heavier or slipperier stick, a grip held off its place.

A ``Perturbation`` is what issue 37 asks the finger strokes to survive (``ISSUE_BOUNDS``: +-1 mrad
on the hand's joint readings, +-5 % stick mass and friction, +-2 mm grip offset). It builds a
``PerturbedTask``, a ``SongTask`` whose model and servos carry it:

- joint readings (``joint_bias_rad``, ``joint_noise_rad``; ``readings``: the hand's joints, or
  the arm's as well): a position servo pushes with
  kp (target - reading), so a reading off by n is the target moved by -n. A constant error on
  every hand joint (a calibration off by ``joint_bias_rad``) and a fresh uniform error within
  +-``joint_noise_rad`` per joint at every 100 Hz PD update (the encoder's noise) are taken off
  the hand's servo targets. The settle is not perturbed: the grip is the same, its servos then read
  wrong.
- stick mass (``stick_mass_scale``): its mass and inertia scaled together (the same shape, a
  denser wood).
- stick friction (``stick_friction_scale``): the sliding friction of the stick's contacts with the
  hand. MuJoCo takes the larger of two geoms' coefficients (the back fingers' soft pads follow the
  stick's), so the stick's and the hand's geoms are scaled together; the kit's heads set their own
  friction with the stick (their priority) and keep it.
- grip offset (``grip_offset_m``): the hand grips the stick that much nearer its tip (negative:
  its butt): the stick settles that much further back in the palm, every finger meeting the shaft
  that far from where the grip file has it, and the tip that much nearer the palm.

No perturbation draws from the stage's random state: the white noise has its own generator,
seeded by ``seed`` and restarted at every episode, so each rate of a check sees the same noise.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from dexdrummer.config import ConfigError

# Issue 37's bounds: each factor's half-width.
ISSUE_BOUNDS = {"joint_rad": 0.001, "stick_mass": 0.05, "stick_friction": 0.05, "grip_offset_m": 0.002}


@dataclass(frozen=True)
class Perturbation:
    seed: int = 0  # the white reading noise's generator
    joint_noise_rad: float = 0.0  # half-width of the uniform reading noise, every PD update, every hand joint
    joint_bias_rad: float = 0.0  # a constant reading error on every hand joint (signed)
    stick_mass_scale: float = 1.0
    stick_friction_scale: float = 1.0
    grip_offset_m: float = 0.0  # + : gripped nearer the tip
    readings: str = "hand"  # whose joint readings are off: "hand", or "all" (the arm's as well)

    def __post_init__(self):
        problems = []
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            problems.append(f"seed must be a whole number >= 0, not {self.seed!r}")
        if not 0.0 <= self.joint_noise_rad <= 0.05:
            problems.append(f"joint_noise_rad is a noise half-width within [0, 0.05] rad, not {self.joint_noise_rad:g}")
        if not abs(self.joint_bias_rad) <= 0.05:
            problems.append(f"joint_bias_rad must be within +-0.05 rad, not {self.joint_bias_rad:g}")
        for key in ("stick_mass_scale", "stick_friction_scale"):
            if not 0.5 <= getattr(self, key) <= 2.0:
                problems.append(f"{key} must be within [0.5, 2], not {getattr(self, key):g}")
        if self.readings not in READINGS:
            problems.append(f"readings must be one of {', '.join(READINGS)}, not {self.readings!r}")
        if not abs(self.grip_offset_m) <= 0.01:
            problems.append(f"grip_offset_m must be within +-0.01 m, not {self.grip_offset_m:g}")
        if problems:
            raise ConfigError("perturb." + "; perturb.".join(problems))

    @property
    def is_nominal(self) -> bool:
        return self == Perturbation(seed=self.seed)

    def label(self) -> str:
        """A short name of what is off ("nominal" when nothing is)."""
        parts = []
        if self.joint_bias_rad:
            parts.append(f"bias {self.joint_bias_rad * 1000:+g} mrad")
        if self.joint_noise_rad:
            parts.append(f"noise {self.joint_noise_rad * 1000:g} mrad (seed {self.seed})")
        if self.stick_mass_scale != 1.0:
            parts.append(f"mass {(self.stick_mass_scale - 1) * 100:+.3g} %")
        if self.stick_friction_scale != 1.0:
            parts.append(f"friction {(self.stick_friction_scale - 1) * 100:+.3g} %")
        if self.grip_offset_m:
            parts.append(f"grip {self.grip_offset_m * 1000:+.3g} mm")
        if self.readings != "hand" and (self.joint_bias_rad or self.joint_noise_rad):
            parts.append(f"readings: {self.readings} joints")
        return ", ".join(parts) or "nominal"


READINGS = ("hand", "all")
PERTURB_KEYS = tuple(f.name for f in fields(Perturbation))


def perturbation_from_options(options: dict[str, str]) -> Perturbation:
    """A ``Perturbation`` from a command's ``perturb.KEY=VALUE`` options (keys without the prefix);
    a bad key or value is one ``ConfigError`` line."""
    unknown = sorted(set(options) - set(PERTURB_KEYS))
    if unknown:
        raise ConfigError(f"unknown perturb.{unknown[0]} (perturb. takes {', '.join(PERTURB_KEYS)})")
    values = {}
    for key, text in options.items():
        try:
            values[key] = int(text) if key == "seed" else text if key == "readings" else float(text)
        except ValueError:
            kind = "a whole number" if key == "seed" else "a number"
            raise ConfigError(f"perturb.{key} must be {kind}, not {text!r}") from None
    return Perturbation(**values)


def table_cases(n_random: int = 3, seed: int = 0) -> list[Perturbation]:
    """The robustness table's cases: nominal, each factor alone at each end of its issue bound (the
    reading error as a constant bias of either sign, and as white noise), then ``n_random`` with
    every factor drawn uniformly within its bound (the white noise at its bound, seeded)."""
    b = ISSUE_BOUNDS
    cases = [Perturbation(),
             Perturbation(joint_bias_rad=b["joint_rad"]), Perturbation(joint_bias_rad=-b["joint_rad"]),
             Perturbation(joint_noise_rad=b["joint_rad"], seed=1),
             Perturbation(joint_noise_rad=b["joint_rad"], seed=1, readings="all")]
    for sign in (1.0, -1.0):
        cases.append(Perturbation(stick_mass_scale=1.0 + sign * b["stick_mass"]))
    for sign in (1.0, -1.0):
        cases.append(Perturbation(stick_friction_scale=1.0 + sign * b["stick_friction"]))
    for sign in (1.0, -1.0):
        cases.append(Perturbation(grip_offset_m=sign * b["grip_offset_m"]))
    rng = np.random.default_rng(seed)
    for k in range(n_random):
        u = rng.uniform(-1.0, 1.0, size=4)
        cases.append(Perturbation(
            seed=100 + k, joint_noise_rad=b["joint_rad"], joint_bias_rad=round(float(u[0] * b["joint_rad"]), 5),
            stick_mass_scale=round(float(1.0 + u[1] * b["stick_mass"]), 4),
            stick_friction_scale=round(float(1.0 + u[2] * b["stick_friction"]), 4),
            grip_offset_m=round(float(u[3] * b["grip_offset_m"]), 5)))
    return cases


def make_perturbed_env(cfg, perturbation: Perturbation, seed: int | None = None):
    """A composer environment of ``cfg`` (``composer_env.make_composer_env``) with ``perturbation``."""
    from dexdrummer.envs.composer_env import make_composer_env

    return make_composer_env(cfg, seed=seed, task_factory=lambda c: PerturbedTask(c, perturbation))


def _perturbed_task_class():
    from dexdrummer.envs.task import SongTask

    class _PerturbedTask(SongTask):
        """A ``SongTask`` carrying a ``Perturbation`` (the module docstring)."""

        def __init__(self, cfg, perturbation: Perturbation):
            self.perturbation = p = perturbation
            super().__init__(replace(cfg, stick_friction=cfg.stick_friction * p.stick_friction_scale))
            # The grip offset: the stick's frame (its fulcrum) sits that far toward its butt from
            # where the palm holds it; the settle welds it there and closes the fingers on it.
            spec = self.grasp_spec
            axis = spec.axis_in_palm / np.linalg.norm(spec.axis_in_palm)
            self.grasp_spec = replace(spec, fulcrum_in_palm=spec.fulcrum_in_palm - p.grip_offset_m * axis)
            for stick in self.sticks:
                inertial = stick.mjcf_model.find("body", "stick").inertial
                inertial.mass = inertial.mass * p.stick_mass_scale
                inertial.diaginertia = tuple(np.asarray(inertial.diaginertia) * p.stick_mass_scale)
            if p.stick_friction_scale != 1.0:  # the stick's own geoms took it from the config
                for hand in self.hands:
                    for geom in hand.mjcf_model.find_all("geom"):
                        if geom.friction is not None:
                            slide, *rest = geom.friction
                            geom.friction = (slide * p.stick_friction_scale, *rest)
            self._reading_rng = np.random.default_rng(p.seed)

        def _bind(self, physics):
            super()._bind(physics)
            # The servos whose joint readings are off: the hands' (or every joint's).
            acts = [self._hand_act] + ([self._arm_act] if self.perturbation.readings == "all" else [])
            self._misread_act = np.concatenate([np.asarray(a).reshape(-1) for a in acts])

        def initialize_episode(self, physics, random_state):
            super().initialize_episode(physics, random_state)
            self._reading_rng = np.random.default_rng(self.perturbation.seed)

        def before_substep(self, physics, action, random_state):
            pd_update = self._substep % self.cfg.pd_substeps == 0
            super().before_substep(physics, action, random_state)
            p = self.perturbation
            if pd_update and (p.joint_bias_rad or p.joint_noise_rad):
                acts = self._misread_act
                error = p.joint_bias_rad + (self._reading_rng.uniform(-p.joint_noise_rad, p.joint_noise_rad, acts.size)
                                            if p.joint_noise_rad else 0.0)
                physics.data.ctrl[acts] -= error

    return _PerturbedTask


def PerturbedTask(cfg, perturbation: Perturbation):
    """A ``SongTask`` of ``cfg`` with ``perturbation`` (its class is made on first use, so that this
    module imports without MuJoCo: the CLI validates ``perturb.`` options before the stage loads)."""
    global _TASK_CLASS
    if _TASK_CLASS is None:
        _TASK_CLASS = _perturbed_task_class()
    return _TASK_CLASS(cfg, perturbation)


_TASK_CLASS = None
