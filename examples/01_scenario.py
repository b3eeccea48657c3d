"""Run one headless scenario from Python: the adaptive controller walking with 6 kg.

.venv/bin/python examples/01_scenario.py
"""

import json

from a1studio.scenarios import Scenario, run_scenario

result = run_scenario(Scenario(controller="adaptive", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=10.0))
print(
    json.dumps(
        {k: result[k] for k in ("fell", "z_err_max_m", "pitch_err_max_deg", "forward_m", "theta_hat_final")}, indent=2
    )
)
