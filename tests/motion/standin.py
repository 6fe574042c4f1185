"""A stand-in for krlopt.robot.dynamics.Dynamics in tests: Pinocchio's 6-joint sample arm.

It is not the KR 210 (other masses and axes) but it is a real coupled rigid-body model with
exact RNEA derivatives, which is what the chain-rule tests need. Test helper only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from krlopt.robot.description import load_robot


class PinStandIn:
    def __init__(self, torque_nm=None, acceleration_deg_s2=None, payload_kg: float = 0.0):
        desc = load_robot()
        changes = {}
        if torque_nm is not None:
            changes["torque_nm"] = np.asarray(torque_nm, dtype=float)
        if acceleration_deg_s2 is not None:
            changes["acceleration_deg_s2"] = np.asarray(acceleration_deg_s2, dtype=float)
        self.desc = dataclasses.replace(desc, **changes) if changes else desc
        self.model = pin.buildSampleModelManipulator()
        for inertia in self.model.inertias[1:]:  # heavier links: torques of a few 100 Nm
            inertia.mass = inertia.mass * 50.0
        self.model.inertias[6].mass += payload_kg
        self.data = self.model.createData()

    def torques(self, q, qd, qdd):
        rows = zip(q, qd, qdd, strict=True)
        return np.array([pin.rnea(self.model, self.data, a, b, c) for a, b, c in rows])

    def gravity(self, q):
        return np.array([pin.computeGeneralizedGravity(self.model, self.data, a) for a in q])

    def derivatives(self, q, qd, qdd):
        n = len(q)
        out = np.empty((3, n, 6, 6))
        for k in range(n):
            pin.computeRNEADerivatives(self.model, self.data, q[k], qd[k], qdd[k])
            out[0, k] = self.data.dtau_dq
            out[1, k] = self.data.dtau_dv
            out[2, k] = np.triu(self.data.M) + np.triu(self.data.M, 1).T
        return out[0], out[1], out[2]
