"""The stage's observations (the paper's Table II), its schedule features and the rewards' info.

``ObservationsMixin`` is the part of ``SongTask`` that builds the composer observables, returns
the observations flat and in order for the TorchRL environment, computes the plan and score
features of a control step (``schedule_features``, which a deployment computes from its own
clock), and gathers the privileged ``info`` quantities the reward transforms read.
"""

from __future__ import annotations

import numpy as np
from dm_control.composer.observation import observable

from dexdrummer.envs.servo import ARM_JOINTS
from dexdrummer.kit import PIECE_INDEX, PIECES


def observation_dims(n_hands: int, lookahead: int, n_hand_joints: int) -> dict[str, int]:
    """Table II's observation sizes for ``n_hands`` hands of ``n_hand_joints`` joints each
    (``HandModel.n_joints``) and a plan ``lookahead`` steps ahead."""
    n, L, pieces = n_hands, lookahead, len(PIECES)
    return {"arm_qpos": ARM_JOINTS * n, "hand_qpos": n_hand_joints * n, "stick_head_pos": 3 * n,
            "stick_tail_pos": 3 * n, "plan_stick_head": 3 * n * L, "plan_stick_tail": 3 * n * L,
            "stick_grasped": n, "prev_drum": pieces, "next_drum": pieces, "time_to_next_hit": 1}


class ObservationsMixin:
    """Observations, schedule features and info (see the module docstring); a part of ``SongTask``."""

    def _build_observables(self):
        def arm_qpos(physics):
            return physics.data.qpos[self._arm_joint_qadr].reshape(-1)

        def hand_qpos(physics):
            return physics.data.qpos[self._hand_joint_qadr].reshape(-1)

        def stick_head_pos(physics):
            return physics.data.site_xpos[self._tip_site].reshape(-1)

        def stick_tail_pos(physics):
            return physics.data.site_xpos[self._tail_site].reshape(-1)

        # The rest is computed once per control step, in _update_step_state.
        def plan_stick_head(physics):
            return self._plan_ahead[0].reshape(-1)

        def plan_stick_tail(physics):
            return self._plan_ahead[1].reshape(-1)

        def stick_grasped(physics):
            return self._held.astype(np.float64)

        def prev_drum(physics):
            return self._prev_drum

        def next_drum(physics):
            return self._next_drum

        def time_to_next_hit(physics):
            return self._time_to_next

        self._observation_fns = {}
        obs = {}
        for name, fn in (("arm_qpos", arm_qpos), ("hand_qpos", hand_qpos), ("stick_head_pos", stick_head_pos),
                         ("stick_tail_pos", stick_tail_pos), ("plan_stick_head", plan_stick_head),
                         ("plan_stick_tail", plan_stick_tail), ("stick_grasped", stick_grasped),
                         ("prev_drum", prev_drum), ("next_drum", next_drum),
                         ("time_to_next_hit", time_to_next_hit)):
            ob = observable.Generic(fn)
            ob.enabled = True
            obs[name] = ob
            self._observation_fns[name] = fn
        return obs

    def observation(self, physics) -> dict[str, np.ndarray]:
        """The Table II observations now (what the composer observables return)."""
        return {name: np.asarray(ob.observation_callable(physics)()) for name, ob in self._task_observables.items()}

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The Table II observations' names, in the order of ``observation_parts``."""
        return tuple(self._observation_fns)

    def observation_parts(self, physics) -> list[np.ndarray]:
        """The Table II observations now, each flat, in ``observation_names`` order: what the
        composer observables return, without building their callables at every step."""
        return [fn(physics) for fn in self._observation_fns.values()]

    def observation_dims(self) -> dict[str, int]:
        return observation_dims(self.n_hands, self.cfg.lookahead, self.hand_model.n_joints)

    def schedule_features(self, step: int, t: float) -> dict[str, np.ndarray]:
        """The plan and score features of control step ``step`` at time ``t``, touching no physics.

        ``plan_ahead``: the stick plan's (tip, tail) for steps ``step+1 .. step+lookahead``, each
        (n_hands, lookahead, 3); ``plan_ref``: the plan's (tip, tail) at ``step``, each (n_hands, 3);
        ``prev_drum`` / ``next_drum``: the piece(s) of the last target hit at or before ``t`` and of
        the next one (simultaneous hits set several entries); ``time_to_next_hit``: (1,) seconds.
        What the observations ``plan_stick_*``, ``prev_drum``, ``next_drum`` and
        ``time_to_next_hit`` hold after step ``step`` (a deployment computes them from its clock).
        """
        if self.plan is None:
            raise RuntimeError("the stick plan is made at the first episode: reset the environment first")
        times, onehot = self._target_t, self._onehot_at
        tip_ref, tail_ref = self.plan.window(step - 1, 1)
        k = int(np.searchsorted(times, t, side="right"))  # the next target hit
        none = np.zeros(len(PIECES))
        return {
            "plan_ahead": self.plan.window(step, self.cfg.lookahead),
            "plan_ref": (tip_ref[:, 0], tail_ref[:, 0]),
            "prev_drum": onehot[k - 1] if k > 0 else none,
            "next_drum": onehot[k] if k < len(times) else none,
            "time_to_next_hit": np.array([times[k] - t if k < len(times) else self.episode_s - t]),
        }

    def _update_score_state(self, t: float) -> None:
        """The plan ahead and the score around time ``t`` (``schedule_features`` of this step)."""
        f = self.schedule_features(self._step, t)
        self._plan_ahead = f["plan_ahead"]
        self._plan_ref = f["plan_ref"]
        self._prev_drum = f["prev_drum"]
        self._next_drum = f["next_drum"]
        self._time_to_next = f["time_to_next_hit"]

    def _chord_one_hots(self) -> np.ndarray:
        """For each target hit, the one-hot of every piece struck at the same time."""
        times, pieces = self.score.times, self.score.piece_indices
        out = np.zeros((len(times), len(PIECES)))
        for k in range(len(times)):
            out[k, pieces[np.abs(times - times[k]) < 1e-9]] = 1.0
        return out

    # Privileged info for the rewards -------------------------------------------------------------

    def info(self, physics) -> dict[str, np.ndarray]:
        d = physics.data  # (indexing with id arrays copies: the arrays below are the caller's)
        touch, held = self._touch, self._held
        tip_ref, tail_ref = self._plan_ref
        k_max = 2 * self.n_hands
        step_hits = np.full((k_max, 4), -1.0)
        for i, hit in enumerate(self._step_hits[:k_max]):
            step_hits[i] = (hit.time_s, PIECE_INDEX[hit.piece], hit.hand, hit.velocity)
        return {
            "fingertip_contacts": touch.sum(axis=1).astype(np.int64),
            "thumb_tip_pos": d.site_xpos[self._thumb_site],
            "index_tip_pos": d.site_xpos[self._index_site],
            "fulcrum_pos": d.site_xpos[self._fulcrum_site],
            "arm_qfrc": d.actuator_force[self._arm_act],
            "arm_qvel": d.qvel[self._arm_joint_dadr],
            "arm_speed_ratio": self._speed_peak.max(axis=1),
            "stick_grasped": held,
            "stick_tip_pos": d.site_xpos[self._tip_site],
            "stick_tail_pos": d.site_xpos[self._tail_site],
            "stick_tip_ref": tip_ref.copy(),
            "stick_tail_ref": tail_ref.copy(),
            "correct_hits": np.array([self._correct_this_step], dtype=np.int64),
            "step_hits": step_hits,
            "n_step_hits": np.array([len(self._step_hits)], dtype=np.int64),
            "fulcrum_drift": self._drift.copy(),
            "stick_kit_contact": np.array([self.stick_kit_contact]),
        }

    def info_shapes(self) -> dict[str, tuple[tuple[int, ...], type]]:
        n = self.n_hands
        f, i, b = np.float32, np.int64, bool
        return {"fingertip_contacts": ((n,), i), "thumb_tip_pos": ((n, 3), f), "index_tip_pos": ((n, 3), f),
                "fulcrum_pos": ((n, 3), f), "arm_qfrc": ((n, 7), f), "arm_qvel": ((n, 7), f),
                "arm_speed_ratio": ((n,), f),
                "stick_grasped": ((n,), b), "stick_tip_pos": ((n, 3), f), "stick_tail_pos": ((n, 3), f),
                "stick_tip_ref": ((n, 3), f), "stick_tail_ref": ((n, 3), f), "correct_hits": ((1,), i),
                "step_hits": ((2 * n, 4), f), "n_step_hits": ((1,), i), "fulcrum_drift": ((n,), f),
                "stick_kit_contact": ((1,), b)}
