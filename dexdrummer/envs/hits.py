"""Hit detection at every physics step.

A hit is the onset of contact between a stick and a playing surface after that
stick was out of contact with that surface for a debounce interval, so a stick
resting on a head is one hit, and a rebound or a contact that flickers while the
stick lies on a head does not count again. Each hit records its time, piece,
hand and impact speed (the stick's velocity along the contact normal at the
contact point, before the contact acts), mapped to a MIDI velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dexdrummer.kit import PIECES
from dexdrummer.music.score import Hit, Score

DEFAULT_DEBOUNCE_S = 0.03
FULL_VELOCITY_SPEED = 4.0  # m/s of impact that plays MIDI velocity 127


def speed_to_velocity(speed: float) -> int:
    """Linear in impact speed: 0 m/s -> 1, ``FULL_VELOCITY_SPEED`` and above -> 127."""
    return int(np.clip(round(1 + 126 * speed / FULL_VELOCITY_SPEED), 1, 127))


@dataclass(frozen=True)
class DetectedHit:
    time_s: float
    piece: str
    hand: int
    speed: float  # m/s
    velocity: int


class HitDetector:
    """Finds stick-surface contact onsets in a MuJoCo model.

    Args:
        stick_geoms: per hand, the geom ids of its stick.
        stick_bodies: per hand, the stick's body id.
        surface_geoms: piece name to the geom id of its playing surface.
        contact_sensors: ``sensordata`` addresses, one per stick, of contact sensors (``data="found"``)
            between that stick and the whole kit, added in a block: reading them is far cheaper than
            scanning the contact list at every physics step.
        debounce_s: how long a stick must have been off a surface for a new hit.
    """

    def __init__(self, model, stick_geoms, stick_bodies, surface_geoms: dict[str, int], contact_sensors,
                 debounce_s: float = DEFAULT_DEBOUNCE_S):
        self.debounce_s = debounce_s
        self.n_hands = len(stick_geoms)
        self._stick_of = np.full(model.ngeom, -1, dtype=np.int64)
        for hand, geoms in enumerate(stick_geoms):
            self._stick_of[np.asarray(geoms)] = hand
        self._piece_of = np.full(model.ngeom, -1, dtype=np.int64)
        for piece, gid in surface_geoms.items():
            self._piece_of[gid] = PIECES.index(piece)
        self._stick_bodies = np.asarray(stick_bodies)
        adr = np.asarray(contact_sensors, dtype=np.int64).reshape(-1)
        if len(adr) != self.n_hands or np.any(np.diff(adr) != 1):
            raise ValueError("contact_sensors: one sensor per stick, at consecutive addresses")
        self._sensors = slice(int(adr[0]), int(adr[-1]) + 1)  # a view into sensordata, not a copy
        self._vel = np.zeros(6)
        self.reset()

    def reset(self) -> None:
        self._touching = np.zeros((self.n_hands, len(PIECES)), dtype=bool)
        self._last_contact = np.full((self.n_hands, len(PIECES)), -np.inf)
        self._any_touching = False
        self.hits: list[DetectedHit] = []

    @property
    def touching_any(self) -> bool:
        """Whether any stick touched any surface after the last update."""
        return self._any_touching

    @property
    def sensor_slice(self) -> slice:
        """Where the per-stick contact sensors sit in ``sensordata``."""
        return self._sensors

    def touching(self) -> np.ndarray:
        """(n_hands, 7): which stick touches which piece now."""
        return self._touching.copy()

    def update(self, model, data) -> list[DetectedHit]:
        """Call after every physics step; returns the hits that began in it."""
        # The common case, on the hot path at every physics step: no stick touches any surface.
        if not data.sensordata[self._sensors].any():
            if self._any_touching:
                self._touching[:] = False
                self._any_touching = False
            return []
        geoms = data.contact.geom[:data.ncon]
        now = np.zeros_like(self._touching)
        new: list[DetectedHit] = []
        s1, s2 = self._stick_of[geoms[:, 0]], self._stick_of[geoms[:, 1]]
        p1, p2 = self._piece_of[geoms[:, 0]], self._piece_of[geoms[:, 1]]
        hand = np.where(s1 >= 0, s1, s2)
        piece = np.where(s1 >= 0, p2, p1)
        rows = np.flatnonzero((hand >= 0) & (piece >= 0))
        t = data.time - model.opt.timestep  # contacts after mj_step belong to the state before it
        for i in rows:
            h, p = int(hand[i]), int(piece[i])
            if now[h, p]:
                continue
            now[h, p] = True
            if not self._touching[h, p] and t - self._last_contact[h, p] >= self.debounce_s:
                speed = self._impact_speed(model, data, int(i), h)
                hit = DetectedHit(float(t), PIECES[p], h, speed, speed_to_velocity(speed))
                new.append(hit)
        self._last_contact[now] = t
        self._touching = now
        self._any_touching = bool(now.any())
        self.hits.extend(new)
        return new

    def _impact_speed(self, model, data, contact_index: int, hand: int) -> float:
        body = int(self._stick_bodies[hand])
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, self._vel, 0)
        c = data.contact[contact_index]
        v = self._vel[3:] + np.cross(self._vel[:3], c.pos - data.xpos[body])
        return float(abs(v @ c.frame[:3]))

    def score(self, name: str = "played", end_s: float | None = None, tempo_bpm: float = 120.0) -> Score:
        """The hits so far as a music ``Score``."""
        hits = tuple(Hit(h.time_s, h.piece, h.velocity) for h in self.hits)
        return Score(hits, name, tempo_bpm, -1.0 if end_s is None else max(end_s, hits[-1].time_s if hits else 0))
