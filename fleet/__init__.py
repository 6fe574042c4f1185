"""Fleet analysis: move savings x production figures -> kWh, EUR, CO2 per year."""
