"""The embedded rule expert: a knowledge-based highway driver, as a teacher or a baseline."""

from __future__ import annotations

import gymnasium

from sarad import _core
from sarad.env import HighwayEnv


def core_env(env: gymnasium.Env) -> _core.Env:
    """The C++ env under a sarad env and its wrappers; ``TypeError`` for any other env."""
    inner = getattr(env, "unwrapped", env)
    if not isinstance(inner, HighwayEnv):
        raise TypeError(f"expected a sarad env (sarad.make / gymnasium.make('sarad/...')), got {type(inner).__name__}")
    return inner._core


class RuleExpert:
    """sarad's rule expert (the ``RuleExpert`` of the C++ library).

    Keeps a safe time gap to its leader, overtakes on a free and faster adjacent lane, returns
    right when safe and uses only available actions. With ``lookahead > 0`` each proposal is
    checked by simulating it that many policy steps ahead in a copy of the env (an oracle:
    ``lookahead=0`` uses the rules alone, what the scene text shows).
    """

    def __init__(self, lookahead: int = _core.RULE_EXPERT_LOOKAHEAD) -> None:
        self._core = _core.RuleExpert(lookahead)
        self.lookahead = lookahead

    def act(self, env: gymnasium.Env) -> int:
        """The expert's action (0..4) for the env's current state."""
        return self._core.act(core_env(env))
