"""Fleet analysis: move savings x production figures -> kWh, EUR, CO2 per year.

``read_inventory(path)`` and ``read_savings(path)`` read and validate the two CSV files,
``fleet_table(inventory, savings, price, co2, efficiency)`` joins them into a
:class:`FleetResult`; ``fleet.output`` turns it into JSON, a table or a CSV file and
``fleet.plot.plot_savings`` into a PNG bar chart (matplotlib is imported only there).
"""

from .compute import (
    DEFAULT_CO2_KG_PER_KWH,
    DEFAULT_EFFICIENCY,
    DEFAULT_PRICE_EUR_PER_KWH,
    FLEET_COLUMNS,
    FleetResult,
    fleet_table,
)
from .inventory import read_inventory
from .savings import read_savings

__all__ = [
    "DEFAULT_CO2_KG_PER_KWH", "DEFAULT_EFFICIENCY", "DEFAULT_PRICE_EUR_PER_KWH", "FLEET_COLUMNS",
    "FleetResult", "fleet_table", "read_inventory", "read_savings",
]
