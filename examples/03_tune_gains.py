"""Sweep one gain headlessly and compare, the way the studio's sliders would.

.venv/bin/python examples/03_tune_gains.py
"""

from a1studio.scenarios import Scenario, run_scenario

for kp_z in (30.0, 50.0, 80.0):
    r = run_scenario(Scenario(payload_kg=6.0, duration_s=3.0, overrides={"pd.kp_z": kp_z}))
    print(
        f"K_P,z = {kp_z:5.1f}: baseline sag {100 * r['z_err_final_m']:.1f} cm "
        f"(predicted {100 * 6.0 * 9.81 / (12.45 * kp_z):.1f} cm)"
    )
