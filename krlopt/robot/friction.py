"""Joint friction of a robot description's ``[friction]`` section (domain.md section 9).

Per axis i, in controller axes (gear output, Nm; qd in rad/s), friction always opposes the
motion, so its power tau_f * qd is never negative::

    tau_f = (F_c + F_s * exp(-(qd / v_st)^2)) * tanh(qd / v_s) + F_v * qd

``F_c`` Coulomb [Nm], ``F_v`` viscous [Nm s/rad], ``F_s`` the optional static (Stribeck) excess
over Coulomb [Nm] with its decay speed ``v_st`` [rad/s]. sign(qd) is smoothed as tanh(qd / v_s)
with ``v_s`` [rad/s] (default 0.01 rad/s = 0.57 deg/s): at rest the friction is exactly 0 (a
holding arm has no friction torque, gravity is unchanged), above 3 v_s it is the Coulomb value
within 0.5 %, and the function is smooth, so the optimiser's gradients stay exact. Friction
depends on qd only; its derivative d tau_f / d qd is :meth:`Friction.slope`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import RobotError

DEFAULT_SIGN_SPEED = 0.01  # rad/s, the tanh smoothing of sign(qd)


@dataclass(frozen=True)
class Friction:
    """Per-axis friction parameters (each (6,)) and the tanh smoothing speed."""

    coulomb_nm: np.ndarray
    viscous_nms: np.ndarray
    static_nm: np.ndarray
    stribeck_rad_s: np.ndarray
    sign_speed_rad_s: float = DEFAULT_SIGN_SPEED
    source: str = ""

    def torque(self, qd, sign=None) -> np.ndarray:
        """Friction torques (N, 6) [Nm] at axis speeds qd (N, 6) [rad/s] (real or complex);
        ``sign``: :meth:`sign_of` ``qd`` when the caller has it (frictions with the same
        ``sign_speed_rad_s`` on one motion share it), left unchanged."""
        qd = np.asarray(qd)
        fresh = sign is None
        s = self.sign_of(qd) if fresh else sign
        if qd.dtype == np.float64 and not self._static:  # F_s exp(..) = 0 exactly: not computed
            if fresh:
                s *= self.coulomb_nm  # in place: the same products and sum as F_c s + F_v qd
            else:
                s = self.coulomb_nm * s
            s += self.viscous_nms * qd
            return s
        return (self.coulomb_nm + self.static_nm * np.exp(-(qd / self.stribeck_rad_s) ** 2)) * s \
            + self.viscous_nms * qd

    def sign_of(self, qd) -> np.ndarray:
        """The smoothed sign(qd), tanh(qd / v_s), of :meth:`torque`."""
        return np.tanh(np.asarray(qd) / self.sign_speed_rad_s)

    @cached_property
    def _static(self) -> bool:
        """Whether any axis has a static excess (F_s > 0)."""
        return bool(self.static_nm.any())

    def slope(self, qd) -> np.ndarray:
        """d tau_f / d qd (N, 6) [Nm s/rad]: friction's only derivative (axis by axis)."""
        qd = np.asarray(qd, dtype=float)
        vs = self.sign_speed_rad_s
        s = np.tanh(qd / vs)
        ds = (1.0 - s * s) / vs
        g = np.exp(-(qd / self.stribeck_rad_s) ** 2)
        dg = -2.0 * qd / self.stribeck_rad_s ** 2 * g
        return (self.coulomb_nm + self.static_nm * g) * ds + self.static_nm * dg * s + self.viscous_nms

    def power(self, qd) -> np.ndarray:
        """Friction power (N, 6) [W], >= 0."""
        qd = np.asarray(qd, dtype=float)
        return self.torque(qd) * qd

    def key(self) -> tuple:
        """Hashable identity (part of the dynamics cache key)."""
        return tuple(tuple(map(float, a)) for a in (self.coulomb_nm, self.viscous_nms, self.static_nm,
                                                    self.stribeck_rad_s)) + (self.sign_speed_rad_s,)

    def scaled(self, coulomb: float = 1.0, viscous: float = 1.0) -> Friction:
        """The same friction with the Coulomb (and static) and viscous terms scaled."""
        return Friction(self.coulomb_nm * coulomb, self.viscous_nms * viscous, self.static_nm * coulomb,
                        self.stribeck_rad_s, self.sign_speed_rad_s, self.source)


def _axes(table: dict, key: str, path, default=None) -> np.ndarray:
    value = table.get(key, default)
    if value is None:
        raise RobotError(f"{path}: [friction] needs {key} (six values)")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)  # not numbers: the message below
    if arr.shape != (6,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise RobotError(f"{path}: [friction] {key} must be six finite values >= 0, got {value!r}")
    return arr


def load_friction(desc) -> Friction | None:
    """The ``[friction]`` section of a robot description (``desc.raw``), or None without one."""
    table = desc.raw.get("friction") if getattr(desc, "raw", None) else None
    if not table:
        return None
    path = desc.path
    zeros = [0.0] * 6
    vs = table.get("sign_speed_rad_s", DEFAULT_SIGN_SPEED)
    if isinstance(vs, bool) or not isinstance(vs, int | float) or not np.isfinite(vs) or not vs > 0:
        raise RobotError(f"{path}: [friction] sign_speed_rad_s must be a finite number > 0, got {vs!r}")
    vs = float(vs)
    stribeck = _axes(table, "stribeck_rad_s", path, [0.05] * 6)
    if np.any(stribeck <= 0):
        raise RobotError(f"{path}: [friction] stribeck_rad_s must be > 0")
    return Friction(
        coulomb_nm=_axes(table, "coulomb_nm", path),
        viscous_nms=_axes(table, "viscous_nms", path),
        static_nm=_axes(table, "static_nm", path, zeros),
        stribeck_rad_s=stribeck,
        sign_speed_rad_s=vs,
        source=str(table.get("source", "")),
    )
