"""The collision shield: a learned predictor with rule-based fallbacks, for any agent."""

from __future__ import annotations

import os
from typing import Any

import gymnasium

from sarad import _core
from sarad.expert import core_env


class Shield:
    """The shield of ``sarad eval --shield all``: the same predictor file, thresholds and rules.

    When the predicted P(collision | state, action) exceeds ``threshold``, the action is
    replaced: by emergency braking (above ``high_risk_threshold``, or when the front gap is
    under the minimum safe distance), else by lane keeping, else by the available action of
    lowest risk. Load it with :meth:`load`.
    """

    def __init__(self, core: _core.Shield) -> None:
        self._core = core

    @classmethod
    def load(
        cls,
        path: str | os.PathLike,
        *,
        threshold: float | None = None,
        high_risk_threshold: float | None = None,
    ) -> Shield:
        """A shield from a predictor file (``sarad fit-predictor``) or a run directory.

        A run directory brings its ``[shield]`` settings and predictor; ``threshold`` and
        ``high_risk_threshold`` override them. Raises ``FileNotFoundError`` for a missing
        predictor, ``ValueError`` for a corrupt one or one this build cannot run (the neural
        predictor needs LibTorch, which the Python extension leaves out: use gbdt-lr).
        """
        return cls(_core.Shield.load(os.fspath(path), threshold, high_risk_threshold))

    def risk(self, env: gymnasium.Env, action: int) -> float:
        """P(collision | the env's state, action), on the scale ``threshold`` applies to."""
        return self._core.risk(core_env(env), int(action))

    def screen(self, env: gymnasium.Env, action: int) -> tuple[int, float, str]:
        """(executed_action, risk of the proposed action, reason); reason is "" when kept."""
        return self._core.screen(core_env(env), int(action))

    @property
    def threshold(self) -> float:
        return self._core.threshold

    @property
    def high_risk_threshold(self) -> float:
        return self._core.high_risk_threshold

    @property
    def predictor(self) -> str:
        """The predictor file."""
        return self._core.predictor

    @property
    def stats(self) -> dict[str, int]:
        """Counts: screened, interventions, and interventions by reason."""
        return self._core.stats


class ShieldWrapper(gymnasium.Wrapper):
    """Screens every action through a :class:`Shield` before it reaches the env.

    ``info["shield"]`` tells what happened: ``proposed`` and executed ``action``, whether the
    shield ``intervened``, the proposal's ``risk`` and the ``reason``.
    """

    def __init__(self, env: gymnasium.Env, shield: Shield) -> None:
        core_env(env)  # a sarad env, or TypeError now rather than at the first step
        super().__init__(env)
        self.shield = shield

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        proposed = int(action)
        executed, risk, reason = self.shield.screen(self.env, proposed)
        obs, reward, terminated, truncated, info = self.env.step(executed)
        info["shield"] = {
            "proposed": proposed,
            "action": executed,
            "intervened": executed != proposed,
            "risk": risk,
            "reason": reason,
        }
        return obs, reward, terminated, truncated, info
