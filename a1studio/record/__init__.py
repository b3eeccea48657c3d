"""Recording runs to MCAP: the channel schema, the loop-side capture, the writer process, reading back,
re-simulation, export and the sessions folder (see each module)."""
