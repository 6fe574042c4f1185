"""No move is free: check a move's figures against the energy the robot draws at the grid.

The power models (dc-bus, per-axis, regen) count gear-side work only. A move that gravity
drives costs 0 J at the DC link, yet it draws its drive losses and the holding power from the
grid; a "saving" that only turns more of a move into regenerated energy (which the KR C's
drives burn in the brake resistor instead of returning it) does not reach the meter. The
pipeline calls :func:`saving_notes` with the simulations before and after the via point; every
sentence it returns goes into the move's reason.
"""

from __future__ import annotations

ARTEFACT_SHARE = 0.5  # a saving is an artefact when less than this share of it reaches the grid
FREE_J = 1.0  # a move "costs nothing" in a model below this [J]


def is_artefact(before, after, model: str) -> bool:
    """Whether the ``model`` saving of after against before is a model artefact: less than
    :data:`ARTEFACT_SHARE` of it reaches the grid (the via point is then not worth writing)."""
    if model == "grid" or "grid" not in before.energies:
        return False
    saving = before.energies[model] - after.energies[model]
    grid_saving = before.energies["grid"] - after.energies["grid"]
    return saving > FREE_J and grid_saving < ARTEFACT_SHARE * saving


def artefact_note(before, after, model: str) -> str | None:
    """The sentence when the ``model`` saving of after against before is a model artefact
    (less than :data:`ARTEFACT_SHARE` of it reaches the grid: not worth writing), else None."""
    if not is_artefact(before, after, model):
        return None
    saving = before.energies[model] - after.energies[model]
    grid_saving = before.energies["grid"] - after.energies["grid"]
    p0, p1 = before.grid_parts, after.grid_parts

    def grew(*keys):
        return sum(p1.get(k, 0.0) - p0.get(k, 0.0) for k in keys)

    losses, burnt = grew("copper_j", "iron_j", "inverter_j"), grew("brake_resistor_j")
    gap = 0.25 * (saving - grid_saving)  # a cause is named when it explains a fair part of the gap
    why = [f"the drive losses grow by {losses:.0f} J"] if losses > max(FREE_J, gap) else []
    if burnt > max(FREE_J, gap):
        why.append(f"{burnt:.0f} J more is regenerated energy the drives cannot return (brake resistor)")
    return (f"model artefact: the {saving:.0f} J {model} saving is {grid_saving:.0f} J at the grid"
            + (f" ({'; '.join(why)})" if why else ""))


def saving_notes(before, after, model: str) -> list[str]:
    """Sentences on the model artefacts the optimiser exploited (empty when there are none).

    ``before``/``after``: :class:`krlopt.motion.simulate.Simulation` of the move without and with
    the via point (``energies`` must hold ``grid``); ``model``: the reported energy model.
    """
    notes = []
    if model == "grid" or "grid" not in before.energies:
        return notes
    e0, e1 = before.energies[model], after.energies[model]
    g0, g1 = before.energies["grid"], after.energies["grid"]
    saving, grid_saving = e0 - e1, g0 - g1
    if e0 < FREE_J:
        notes.append(f"the move costs {e0:.0f} J {model}: gravity drives it, but it draws {g0:.0f} J "
                     "from the grid (drive losses, holding power)")
    elif e1 < FREE_J and saving > FREE_J:
        notes.append(f"the via point lets gravity drive the move ({e1:.0f} J {model}, a "
                     f"{100 * saving / e0:.0f} % saving); at the grid it still draws {g1:.0f} J, the saving "
                     f"there is {grid_saving:.0f} J ({100 * grid_saving / g0:.0f} %)")
    artefact = artefact_note(before, after, model)
    if artefact:
        notes.append(artefact)
    return notes
