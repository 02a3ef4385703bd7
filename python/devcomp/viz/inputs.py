"""What a figure takes: recorded evaluations, or a genome it simulates with record=True itself."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..sim import Evaluation, SimConfig, evaluate
from .look import environment_of

__all__ = ["record", "labelled", "one_evaluation", "env_name", "fitness_text"]


def record(base, target=None, env=0, config: SimConfig | None = None) -> list[Evaluation]:
    """Simulate a genome with record=True in each environment of `env` (an int or a list)."""
    return [evaluate(base, target, env=int(e), config=config, record=True) for e in np.atleast_1d(env)]


def labelled(behaviour, env, target, config, labels) -> list[tuple[str, Evaluation]]:
    """(label, evaluation) pairs from an Evaluation, a sequence or mapping of them, or weights."""
    if isinstance(behaviour, Evaluation):
        evaluations = [behaviour]
    elif isinstance(behaviour, Mapping):
        labels = list(behaviour) if labels is None else labels
        evaluations = list(behaviour.values())
    elif isinstance(behaviour, (list, tuple)) and behaviour and all(isinstance(b, Evaluation) for b in behaviour):
        evaluations = list(behaviour)
    else:
        evaluations = record(behaviour, target, env, config)
    for evaluation in evaluations:
        evaluation.recording()  # a ValueError if it has no per-step record
    if labels is None:
        labels = [env_name(e) for e in evaluations]
    if len(labels) != len(evaluations):
        raise ValueError(f"{len(labels)} labels for {len(evaluations)} evaluations")
    return list(zip(labels, evaluations))


def one_evaluation(behaviour, env, target, config) -> Evaluation:
    pairs = labelled(behaviour, env, target, config, None)
    if len(pairs) != 1:
        raise ValueError(f"expected one evaluation or one environment, got {len(pairs)}")
    return pairs[0][1]


def env_name(evaluation: Evaluation) -> str:
    env = environment_of(evaluation)
    return "unknown environment" if env is None else env.name


def fitness_text(evaluation: Evaluation) -> str:
    text = f"fitness {evaluation.fitness:.6f}"
    return text + " (fault)" if evaluation.fault else text
