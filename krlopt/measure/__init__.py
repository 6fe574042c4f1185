"""Measured traces: read robot recordings, energy per move, comparison with the model.

read (CSV / RSI log -> Trace) -> signal (uniform step, speeds, power -> Signals) ->
segment (moves by summed |power|) -> measure (energies per move -> Measurement) ->
compare (beside krlopt.motion.simulate) / plot (PNG).
"""
