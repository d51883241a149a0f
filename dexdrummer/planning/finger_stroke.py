"""Finger strokes: the stick pivoting about the fulcrum with the arm still.

Thumb and index keep the fulcrum; the other fingers turn the stick about it. A
stroke is a press profile ``s(t)`` in [0, 1], 1 at a strike and 0 at the top,
reversing sharply at the strike as the arm's strokes do (``1 - |sin|``, the shape
that gave one contact per strike in the grasp probe). At a strike each finger's
flexion joints take the ``strike`` offset of that finger (one for all its flexion
joints or one per joint), at the top the ``top`` offset, in between a blend: a
finger that turns the stick tip-down flexes for the downstroke, one that turns it
tip-up for the upstroke. Which finger does which
depends on where it meets the shaft, so the offsets belong to a grip
(``conf/planner/default.yaml`` has those of the default grip, ``conf/grasps/five_finger.yaml``, held
with its ``finger_stroke`` settings). A stroke may
also have a ``fast`` form (its own offsets, leads and press shape) for strokes ``fast_interval_s`` apart or
closer, blended into the slow form up to ``slow_interval_s``, as a drummer's strokes change with
the tempo. The offsets are added to the grasp's settled finger targets. Where each finger's joints
sit in the hand's joint order is the caller's ``FingerJoints`` (a hand model's data). No composer
imports: the stage applies them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from dexdrummer.description.hand import FINGERS, FingerJoints  # noqa: F401 - the names a stroke's settings may use

MAX_FINGER_LEAD_S = 0.1


@dataclass(frozen=True)
class FingerStrokeParams:
    # The defaults stroke a grip held as for arm strokes (the first stroke of five_finger.yaml,
    # before its finger_stroke settings): grasp-synth's trials rank candidates with them. The
    # default grip's stroke is conf/planner/default.yaml's.
    strike: dict = field(default_factory=lambda: {"middle": 0.12})  # rad per finger at a strike
    top: dict = field(default_factory=lambda: {"index": 0.05, "middle": -0.05, "ring": -0.2})  # at the top
    max_stroke_s: float = 0.5  # in longer gaps the stick waits at the top
    lead_s: float = 0.01  # the press leads the strike by this much (negative: follows it)
    # s, a finger's own lead on top of lead_s (the back fingers moving ahead of the index, say)
    finger_lead_s: dict = field(default_factory=dict)
    lift: float = 0.025  # m: where the arm holds the settled grasp's tip above the piece
    # degrees: the still stick's angle to the piece's head (None: pitched as the arm strokes' poses,
    # 25 degrees below the horizontal, whatever the head's tilt)
    head_pitch_deg: float | None = None
    # The press profile's exponent: each finger presses s ** shape. Above 1 the press narrows about
    # the strike and the stick waits longer near the top, a quicker downstroke from the same top.
    shape: float = 1.0
    # The stroke for strikes fast_interval_s apart or closer (strike, top, lead_s, finger_lead_s,
    # shape; what it leaves out is the slow stroke's); between fast_interval_s and slow_interval_s the
    # two are blended by the interval. Empty: one stroke at every tempo.
    fast: dict = field(default_factory=dict)
    fast_interval_s: float = 0.25
    slow_interval_s: float = 0.5

    def __post_init__(self):
        for side in ("strike", "top"):
            for finger, rad in dict(getattr(self, side)).items():
                if finger not in FINGERS:
                    raise ValueError(f"finger stroke {side}: unknown finger {finger!r} (fingers: {', '.join(FINGERS)})")
                per_joint = np.atleast_1d(np.asarray(rad, dtype=np.float64))
                # How many a finger has is the hand's (FingerJoints.check): here one or a list.
                if per_joint.ndim != 1:
                    raise ValueError(f"finger stroke {side}.{finger}: one offset or one per flexion joint, "
                                     f"not {rad}")
                if not np.all(np.abs(per_joint) <= 1.0):
                    raise ValueError(f"finger stroke {side}.{finger} must be within +-1 rad, not {rad}")
        for finger, lead in dict(self.finger_lead_s).items():
            if finger not in FINGERS:
                raise ValueError(f"finger stroke finger_lead_s: unknown finger {finger!r} (fingers: {', '.join(FINGERS)})")
            if not abs(float(lead)) <= MAX_FINGER_LEAD_S:
                raise ValueError(f"finger stroke finger_lead_s.{finger} must be within +-{MAX_FINGER_LEAD_S} s, not {lead}")
        if self.head_pitch_deg is not None and not 5.0 <= self.head_pitch_deg <= 60.0:
            raise ValueError(f"finger stroke head_pitch_deg is the stick's angle to the head, within [5, 60] "
                             f"degrees, not {self.head_pitch_deg}")
        if not 0.5 <= self.shape <= 4.0:
            raise ValueError(f"finger stroke shape is the press profile's exponent, within [0.5, 4], not {self.shape}")
        if not self.max_stroke_s > 0:
            raise ValueError(f"finger stroke max_stroke_s must be positive, not {self.max_stroke_s}")
        unknown = set(dict(self.fast)) - set(FAST_KEYS)
        if unknown:
            raise ValueError(f"finger stroke fast: unknown keys {sorted(unknown)} (it has {', '.join(FAST_KEYS)})")
        if self.fast:
            try:
                self.fast_form()  # its offsets and leads checked as the slow stroke's are
            except ValueError as exc:
                raise ValueError(str(exc).replace("finger stroke ", "finger stroke fast.", 1)) from None
            if not 0 < self.fast_interval_s < self.slow_interval_s:
                raise ValueError("finger stroke fast_interval_s must be positive and below slow_interval_s, not "
                                 f"{self.fast_interval_s} and {self.slow_interval_s}")

    def fast_form(self) -> "FingerStrokeParams":
        """The stroke for strikes ``fast_interval_s`` apart (the slow one's where ``fast`` is silent)."""
        fast = dict(self.fast)
        return replace(self, fast={}, strike=fast.get("strike", self.strike), top=fast.get("top", self.top),
                       lead_s=float(fast.get("lead_s", self.lead_s)),
                       finger_lead_s=fast.get("finger_lead_s", self.finger_lead_s),
                       shape=float(fast.get("shape", self.shape)))


FAST_KEYS = ("strike", "top", "lead_s", "finger_lead_s", "shape")


def joint_weights(params: FingerStrokeParams, hand: FingerJoints) -> tuple[np.ndarray, np.ndarray]:
    """(n_joints,) offsets at a strike and (n_joints,) at the top, in the hand's joint order."""
    hand.check(params)
    out = []
    for side in (params.strike, params.top):
        w = np.zeros(hand.n_joints)
        for finger, rad in dict(side).items():
            if finger not in hand.flexion:  # a finger the hand lacks, with offsets of 0 (check)
                continue
            # One offset for all of a finger's flexion joints, or one per joint (proximal first).
            w[list(hand.flexion[finger])] = np.asarray(rad, dtype=np.float64)
        out.append(w)
    return out[0], out[1]


def periodic_profile(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Press profile for strikes at multiples of 1 / ``rate_hz``: 1 at a strike, 0 half-way."""
    return 1.0 - np.abs(np.sin(np.pi * rate_hz * np.asarray(t, dtype=np.float64)))


def score_profile(t: np.ndarray, hit_times: np.ndarray, max_stroke_s: float) -> np.ndarray:
    """Press profile for strikes at ``hit_times``: a ``1 - |sin|`` stroke between each two, the
    stick held at the top (0) through any gap longer than ``max_stroke_s``."""
    t = np.asarray(t, dtype=np.float64)
    hits = np.unique(np.asarray(hit_times, dtype=np.float64))
    if hits.size == 0:
        return np.zeros_like(t)
    # The previous and next strike of every sample; before the first a virtual one a stroke
    # earlier, so the first strike is a full stroke, a downstroke from the top. Before that the
    # stick rests as at that virtual strike: starting at the top instead, the first downstroke
    # (from rest, while the arm comes in) missed exercise_240's first note (F1 0.97 against 1.0).
    grid = np.r_[hits[0] - max_stroke_s, hits, np.inf]
    t = np.maximum(t, grid[0])
    k = np.searchsorted(grid, t, side="right")
    prev, nxt = grid[k - 1], grid[np.minimum(k, len(grid) - 1)]
    half = np.minimum((nxt - prev) / 2.0, max_stroke_s / 2.0)
    since, until = t - prev, nxt - t
    # Rising for half a stroke after a strike, falling for half a stroke before the next.
    up = np.where(since < half, np.sin(0.5 * np.pi * np.clip(since / half, 0, 1)), 1.0)
    down = np.where(until < half, np.sin(0.5 * np.pi * np.clip(until / half, 0, 1)), 1.0)
    s = 1.0 - np.minimum(up, down)
    return np.where(np.isfinite(nxt) | (since < half), s, 0.0)


def finger_profiles(profile, t: np.ndarray, params: FingerStrokeParams) -> np.ndarray:
    """(len(t), 5) each finger's press at times ``t``: ``profile`` (times -> press) read ``lead_s``
    and the finger's own ``finger_lead_s`` ahead, raised to the stroke's ``shape``."""
    t = np.asarray(t, dtype=np.float64)
    leads = dict(params.finger_lead_s)
    press = np.stack([profile(t + params.lead_s + float(leads.get(f, 0.0))) for f in FINGERS], axis=1)
    return press if params.shape == 1.0 else np.clip(press, 0.0, 1.0) ** params.shape


def finger_offsets(profile: np.ndarray, params: FingerStrokeParams, hand: FingerJoints) -> np.ndarray:
    """(n, n_joints) finger target offsets for a press profile: (n,) one for every finger, or (n, 5)
    one per finger of ``FINGERS`` (``finger_profiles``)."""
    strike, top = joint_weights(params, hand)
    s = np.asarray(profile, dtype=np.float64)
    s = s[:, list(hand.finger_of_joint)] if s.ndim == 2 else s[:, None]
    return s * strike + (1.0 - s) * top


def stroke_intervals(t: np.ndarray, hit_times: np.ndarray, max_stroke_s: float) -> np.ndarray:
    """(len(t),) the stroke length at times ``t``: each gap between strikes (at most
    ``max_stroke_s``, which the stroke into the first strike and the wait after the last take) at
    its middle, linear between, so that a stroke's form changes smoothly from one tempo to the
    next instead of jumping at a strike."""
    t = np.asarray(t, dtype=np.float64)
    hits = np.unique(np.asarray(hit_times, dtype=np.float64))
    if hits.size == 0:
        return np.full_like(t, max_stroke_s)
    edges = np.r_[hits[0] - max_stroke_s, hits, hits[-1] + max_stroke_s]
    gaps = np.minimum(np.diff(edges), max_stroke_s)
    return np.interp(t, (edges[:-1] + edges[1:]) / 2.0, gaps)


def stroke_offsets(profile, t: np.ndarray, params: FingerStrokeParams, interval, hand: FingerJoints) -> np.ndarray:
    """(len(t), n_joints) the finger target offsets at times ``t``: ``profile`` (times -> press) through
    each finger's lead (``finger_profiles``, ``finger_offsets``), the slow and fast forms blended
    by ``interval`` (s: the stroke's length at each time, or one for all)."""
    slow = finger_offsets(finger_profiles(profile, t, params), params, hand)
    if not params.fast:
        return slow
    fast_form = params.fast_form()
    fast = finger_offsets(finger_profiles(profile, t, fast_form), fast_form, hand)
    span = params.slow_interval_s - params.fast_interval_s
    interval = np.broadcast_to(np.asarray(interval, float), np.shape(t))
    w = np.clip((params.slow_interval_s - interval) / span, 0.0, 1.0)[:, None]
    # Weighted so that each form is exact at its own end (slow + w (fast - slow) is not fast to
    # the last bit at w = 1, and the 4 Hz stroke's figures moved by 0.03 m/s with the slow form)
    return (1.0 - w) * slow + w * fast


def params_from_config(node) -> FingerStrokeParams:
    """``FingerStrokeParams`` from a config node (``planner.fingers``); a bad one is a ValueError."""
    from omegaconf import DictConfig, OmegaConf

    data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node or {})
    if "fast" in data and data["fast"] is None:
        # null: no fast form (planner.fingers.fast=null; an override or planner file of {} merges
        # into the default's fast form and keeps its keys)
        data["fast"] = {}
    try:
        return FingerStrokeParams(**data)
    except TypeError as exc:
        raise ValueError(f"planner.fingers: {exc}") from None
