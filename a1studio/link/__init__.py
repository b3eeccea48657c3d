"""The zenoh link between the studio's controller and a robot-side bridge.

protocol (wire format), config (zenoh sessions), safety (the bridge's command
gate and watchdog), bridge (the robot side), hardware (the real A1 adapter),
client (the controller side), bench (link benchmarks), cli (sub-commands).
"""
