"""Units the fleet figures share (one place, so that :mod:`.compute` and :mod:`.grid` both
import it and neither imports the other back)."""

J_PER_KWH = 3.6e6
