"""Robot descriptions, kinematics (FK, IK, Status/Turn) and rigid-body dynamics."""
