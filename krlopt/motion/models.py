"""Pick a motion model by name: ``controller`` (what the KR C runs) or ``polynomial`` (the thesis')."""

from __future__ import annotations

from .base import DEFAULT_MOTION, MOTION_MODELS, PolynomialMotion


def effective_motion(name: str | None, model: str = "rigid") -> str:
    """``--motion`` as it applies: ``--model thesis2023`` implies the polynomial."""
    if model == "thesis2023":
        return "polynomial"
    name = name or DEFAULT_MOTION
    if name not in MOTION_MODELS:
        raise ValueError(f"unknown motion model {name!r} (known: {', '.join(MOTION_MODELS)})")
    return name


def motion_model(name: str, duration_s: float | None = None):
    """The model called ``name``; the polynomial needs its fixed ``duration_s``."""
    if name == "polynomial":
        if duration_s is None:
            raise ValueError("the polynomial motion needs a duration")
        return PolynomialMotion(float(duration_s))
    if name == "controller":
        try:
            from .controller import ControllerMotion
        except ImportError as exc:  # pragma: no cover - until the controller model is merged
            raise ValueError(f"the controller motion model is not available ({exc}): "
                             "use --motion polynomial") from None
        return ControllerMotion()
    raise ValueError(f"unknown motion model {name!r} (known: {', '.join(MOTION_MODELS)})")


def has_motion_data(desc) -> bool:
    """Whether the robot description has [motion] data for the controller's motion.

    A description without a [motion] table has none (the caller falls back to the polynomial);
    one WITH a table that is invalid raises :class:`~krlopt.motion.controller.MotionDataError`
    naming the file and the key (a typo must not silently change the motion model).
    """
    from .controller import motion_parameters

    if "motion" not in (getattr(desc, "raw", None) or {}):
        return False
    motion_parameters(desc)
    return True
