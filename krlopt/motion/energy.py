"""Energy models on sampled axis power (domain.md section 4).

All functions take ``power`` of shape (N, 6) [W] (P_i = tau_i * qdot_i per sample) and the
sample step ``dt`` [s], and return joules as E = sum_k P(t_k) * dt (the thesis' eq. 5.7).
The simulation and the optimiser pass dt = t_e / N (N samples, both ends included), i.e.
E = t_e * mean(P): that is the convention behind the thesis' and domain.md's figures
(2426.5 J; with dt = 4 ms at 301 samples it would be 301/300 of that, 2434.6 J).
"""

from __future__ import annotations

import numpy as np

ENERGY_MODELS = ("dc-bus", "per-axis", "regen")
DEFAULT_ENERGY_MODEL = "dc-bus"


def dc_bus(power: np.ndarray, dt: float) -> float:
    """Shared DC link: braking axes feed motoring ones; the net surplus is burnt."""
    return float(np.maximum(power.sum(axis=1), 0.0).sum() * dt)


def per_axis(power: np.ndarray, dt: float) -> float:
    """Every axis' positive work counted on its own (the thesis' objective, eq. 5.6)."""
    return float(np.maximum(power, 0.0).sum() * dt)


def regen(power: np.ndarray, dt: float) -> float:
    """Ideal recovery: the net mechanical work."""
    return float(power.sum() * dt)


def per_axis_breakdown(power: np.ndarray, dt: float) -> np.ndarray:
    """Each axis' positive work (6,) [J]."""
    return np.maximum(power, 0.0).sum(axis=0) * dt


_MODELS = {"dc-bus": dc_bus, "per-axis": per_axis, "regen": regen}


def energy(power: np.ndarray, dt: float, model: str = DEFAULT_ENERGY_MODEL) -> float:
    """Energy [J] of sampled power under ``model`` (one of :data:`ENERGY_MODELS`)."""
    try:
        return _MODELS[model](np.asarray(power, dtype=float), dt)
    except KeyError:
        raise ValueError(f"unknown energy model {model!r} (known: {', '.join(ENERGY_MODELS)})") from None


def all_energies(power: np.ndarray, dt: float) -> dict[str, float]:
    """The three models at once, keyed by name."""
    return {name: fn(np.asarray(power, dtype=float), dt) for name, fn in _MODELS.items()}
