"""The link between the studio's controller and a robot-side bridge, and the bridge's robots.

protocol (zenoh wire format), config (zenoh sessions), safety (the bridge's
command gate, watchdog and ramp), limits (robot-side limit checks), plant
(what the bridge drives), bridge (the robot side), sim_plant (the MuJoCo A1),
hardware (the real A1 over UDP), a1_wire (the A1's low-level datagrams),
remote (the A1's wireless remote), feet (foot-force calibration), client (the
controller side), and the commands: cli (bridge, status, estop, arm,
router), calibrate (calibrate-feet), hold, fake_a1 (fake-a1), bench.
"""
