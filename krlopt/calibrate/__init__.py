"""``krlopt calibrate``: fit the controller model's free constants to a robot's own recordings.

Stages (data flows one way): :mod:`.program` (the program's PTP motions as written, from the
flow analysis) -> :mod:`.recording` (the recording read, its runs found) -> :mod:`.fit` (least
squares over the axis positions and, where recorded, the torques) -> :mod:`.overlay_toml`
(the robot description overlay, interface I4) and :mod:`.plot`. User docs: docs/calibration.md.
"""
